# qdstar: the command-line client of qdstard. Links the generated proto/gRPC code, CLI11,
# nlohmann_json, HDF5 (render reads snapshot files), zlib (PNG) and common/ (exit codes, terminal,
# atomic files, HDF5 handles) -- never the engine or server code.
find_package(gRPC CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)

add_executable(qdstar main.cpp commands.cpp image.cpp input.cpp output.cpp plot.cpp render.cpp rpc.cpp snapshot_commands.cpp watch.cpp)
set_target_properties(qdstar PROPERTIES OUTPUT_NAME qdstar)
target_compile_definitions(qdstar PRIVATE QDSTAR_VERSION="${PROJECT_VERSION}")
target_link_libraries(qdstar PRIVATE qdstar::warnings qdstar::options qdstar::proto gRPC::grpc++ CLI11::CLI11
                                     nlohmann_json::nlohmann_json qdstar::results_json qdstar::cli qdstar::term qdstar::files qdstar::hdf5
                                     ZLIB::ZLIB)
