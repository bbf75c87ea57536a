add_library(qdstar_core INTERFACE)
add_library(qdstar::core ALIAS qdstar_core)
target_include_directories(qdstar_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_core INTERFACE qdstar::options)
