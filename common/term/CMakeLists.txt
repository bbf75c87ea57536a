# qdstar::term: text for terminals and logs: durations, the TTY / NO_COLOR checks, progress bars.
add_library(qdstar_term STATIC duration.cpp terminal.cpp)
add_library(qdstar::term ALIAS qdstar_term)
target_include_directories(qdstar_term PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_term PUBLIC qdstar::options PRIVATE qdstar::warnings)
