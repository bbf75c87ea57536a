# qdstard: the command-line runner (and later the gRPC service). server -> proto, storage, engine.
add_subdirectory(storage)

find_package(CLI11 CONFIG REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
# civetweb (libcivetweb-dev) for the metrics endpoint. Not through its CMake package: Debian 12's
# references the civetweb server binary, which another package ships.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
add_library(qdstar_civetweb INTERFACE)
add_library(qdstar::civetweb ALIAS qdstar_civetweb)
target_include_directories(qdstar_civetweb SYSTEM INTERFACE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(qdstar_civetweb INTERFACE ${CIVETWEB_LIBRARY})

add_executable(qdstard main.cpp convert.cpp json_check.cpp progress.cpp runner.cpp records.cpp jobs.cpp validation.cpp sweeps.cpp curve.cpp
                       scheduler.cpp attempt.cpp observer.cpp sink.cpp folder_watch.cpp slurm.cpp work.cpp hub.cpp service.cpp auth.cpp limits.cpp watch.cpp metrics.cpp)
target_compile_definitions(qdstard PRIVATE QDSTAR_VERSION="${PROJECT_VERSION}")
target_link_libraries(qdstard PRIVATE qdstar::warnings qdstar::options qdstar::engine qdstar::proto qdstar::storage
                                      qdstar::cli qdstar::term
                                      CLI11::CLI11 gRPC::grpc++ gRPC::grpc++_reflection nlohmann_json::nlohmann_json
                                      qdstar::civetweb)
