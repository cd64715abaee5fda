# The HTTP server of `caslayout serve` on Debian's cpp-httplib (libcpp-httplib-dev):
# a compiled library whose header must see the same feature macros it was built with
# (its pkg-config Cflags), so every user of serve/ gets them.
find_library(CASLAYOUT_HTTPLIB_LIBRARY cpp-httplib)
find_path(CASLAYOUT_HTTPLIB_INCLUDE_DIR httplib.h)
if(NOT CASLAYOUT_HTTPLIB_LIBRARY OR NOT CASLAYOUT_HTTPLIB_INCLUDE_DIR)
  message(FATAL_ERROR "caslayout serve needs cpp-httplib: apt-get install libcpp-httplib-dev (scripts/setup.sh does)")
endif()
find_package(Threads REQUIRED)
caslayout_layer(serve caslayout_infer caslayout_relation caslayout_data)
target_include_directories(caslayout_serve PUBLIC ${CASLAYOUT_HTTPLIB_INCLUDE_DIR})
target_link_libraries(caslayout_serve PUBLIC ${CASLAYOUT_HTTPLIB_LIBRARY} Threads::Threads)
target_compile_definitions(caslayout_serve PUBLIC CPPHTTPLIB_OPENSSL_SUPPORT CPPHTTPLIB_ZLIB_SUPPORT
                           CPPHTTPLIB_BROTLI_SUPPORT)
