caslayout_layer(data caslayout_core ZLIB::ZLIB)
get_target_property(_data_type caslayout_data TYPE)
if(_data_type STREQUAL "STATIC_LIBRARY")
  # stb_image is used only inside data/ (image_io.cpp holds its implementation).
  target_include_directories(caslayout_data PRIVATE ${STB_INCLUDE_DIR})
  # The vocabularies and data configs (configs/vocab, configs/data) are compiled
  # into the library, so the binary works from any directory; files given on
  # the command line override them.
  file(GLOB _caslayout_cfgs CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/configs/vocab/*.json
       ${PROJECT_SOURCE_DIR}/configs/data/*.json
       ${PROJECT_SOURCE_DIR}/configs/data/*.txt)
  set(_embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_configs.cpp)
  string(REPLACE ";" "|" _caslayout_cfg_arg "${_caslayout_cfgs}")
  add_custom_command(
    OUTPUT ${_embedded}
    COMMAND ${CMAKE_COMMAND} -DOUT=${_embedded} -DROOT=${PROJECT_SOURCE_DIR}/configs
            "-DFILES=${_caslayout_cfg_arg}" -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_configs.cmake
    DEPENDS ${_caslayout_cfgs} ${CMAKE_CURRENT_SOURCE_DIR}/embed_configs.cmake
    COMMENT "Embedding configs/vocab and configs/data" VERBATIM)
  target_sources(caslayout_data PRIVATE ${_embedded})
endif()
