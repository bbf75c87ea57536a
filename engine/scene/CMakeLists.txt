add_library(qdstar_scene STATIC validate.cpp)
add_library(qdstar::scene ALIAS qdstar_scene)
target_include_directories(qdstar_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_scene PRIVATE qdstar::warnings PUBLIC qdstar::options qdstar::core qdstar::eos qdstar::sph)
