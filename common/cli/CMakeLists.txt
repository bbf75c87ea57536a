# qdstar::cli: the exit codes of qdstar and qdstard (header only).
add_library(qdstar_cli INTERFACE)
add_library(qdstar::cli ALIAS qdstar_cli)
target_include_directories(qdstar_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
