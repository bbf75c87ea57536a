add_library(qdstar_core INTERFACE)
add_library(qdstar::core ALIAS qdstar_core)
target_include_directories(qdstar_core INTERFACE ${PROJECT_SOURCE_DIR}/engine)
target_link_libraries(qdstar_core INTERFACE qdstar::options)
