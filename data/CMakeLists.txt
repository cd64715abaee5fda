caslayout_layer(data caslayout_core ZLIB::ZLIB)
get_target_property(_data_type caslayout_data TYPE)
if(_data_type STREQUAL "STATIC_LIBRARY")
  # stb_image is used only inside data/ (image_io.cpp holds its implementation).
  target_include_directories(caslayout_data PRIVATE ${STB_INCLUDE_DIR})
endif()
