# qdstard: the command-line runner (and later the gRPC service). server -> proto, storage, engine.
add_subdirectory(storage)

find_package(CLI11 CONFIG REQUIRED)

add_executable(qdstard main.cpp convert.cpp progress.cpp runner.cpp)
target_compile_definitions(qdstard PRIVATE QDSTAR_VERSION="${PROJECT_VERSION}")
target_link_libraries(qdstard PRIVATE qdstar::warnings qdstar::options qdstar::engine qdstar::proto qdstar::storage
                                      CLI11::CLI11)
