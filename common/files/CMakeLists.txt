# qdstar::files: files that appear whole or not at all (POSIX open/write/fsync/rename), and free
# space on a disk (disk.cpp).
add_library(qdstar_files STATIC atomic_file.cpp disk.cpp)
add_library(qdstar::files ALIAS qdstar_files)
target_include_directories(qdstar_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_files PUBLIC qdstar::options PRIVATE qdstar::warnings)
