# Client tests: output (JSON of get, tables, progress lines), the SVG plot and reference laws, PNG and
# snapshot rendering (unit), and the command line (exit codes without a server, and the gRPC paths
# against a scripted fake server). End-to-end tests against qdstard live with the service tests.
if(NOT TARGET qdstar)
  return()
endif()

find_package(gRPC CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)
set(client_dir ${PROJECT_SOURCE_DIR}/client)

qdstar_add_test(test_client_output SOURCES test_output.cpp ${client_dir}/input.cpp ${client_dir}/output.cpp ${client_dir}/watch.cpp
  LIBS qdstar::options qdstar::proto qdstar::results_json qdstar::term qdstar::cli nlohmann_json::nlohmann_json LABELS unit)
qdstar_add_test(test_client_plot SOURCES test_plot.cpp ${client_dir}/plot.cpp
  LIBS qdstar::options qdstar::proto LABELS unit)
qdstar_add_test(test_client_image SOURCES test_image.cpp ${client_dir}/image.cpp ${client_dir}/render.cpp
  ${client_dir}/output.cpp LIBS qdstar::options qdstar::proto qdstar::results_json qdstar::term qdstar::cli qdstar::files qdstar::hdf5
  nlohmann_json::nlohmann_json ZLIB::ZLIB
  LABELS unit)
foreach(t test_client_output test_client_plot test_client_image)
  target_include_directories(${t} PRIVATE ${client_dir})
endforeach()

# A QdstarService with canned answers, for the command line's gRPC paths.
add_executable(client_fake_server fake_server.cpp)
target_link_libraries(client_fake_server PRIVATE qdstar::warnings qdstar::options qdstar::proto gRPC::grpc++)

find_program(QDSTAR_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(QDSTAR_SYSTEM_PYTHON NAMES python3)
if(QDSTAR_SYSTEM_PYTHON)
  add_test(NAME qdstar_client_cli
    COMMAND ${QDSTAR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py $<TARGET_FILE:qdstar>
            $<TARGET_FILE:client_fake_server> ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  set_tests_properties(qdstar_client_cli PROPERTIES LABELS unit TIMEOUT 120)
endif()
