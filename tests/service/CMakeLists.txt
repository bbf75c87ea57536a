# Service-side tests: scene conversion, snapshot and summary files, progress, the runner and the CLI.
# Only configured when the server is built.
if(NOT TARGET qdstard)
  return()
endif()

find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json CONFIG REQUIRED)
set(server_dir ${PROJECT_SOURCE_DIR}/server)

qdstar_add_test(test_convert SOURCES test_convert.cpp ${server_dir}/convert.cpp ${server_dir}/json_check.cpp
  LIBS qdstar::options qdstar::engine qdstar::proto nlohmann_json::nlohmann_json LABELS unit)
target_include_directories(test_convert PRIVATE ${server_dir})
target_compile_definitions(test_convert PRIVATE QDSTAR_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/docs/examples")

qdstar_add_test(test_snapshot_writer SOURCES test_snapshot_writer.cpp
  LIBS qdstar::options qdstar::storage hdf5::hdf5 LABELS unit)
qdstar_add_test(test_summary SOURCES test_summary.cpp LIBS qdstar::options qdstar::storage LABELS unit)

qdstar_add_test(test_progress SOURCES test_progress.cpp ${server_dir}/progress.cpp
  LIBS qdstar::options qdstar::engine qdstar::term LABELS unit)
target_include_directories(test_progress PRIVATE ${server_dir})

qdstar_add_test(test_runner SOURCES test_runner.cpp ${server_dir}/runner.cpp ${server_dir}/progress.cpp
  ${server_dir}/convert.cpp ${server_dir}/json_check.cpp LIBS qdstar::options qdstar::engine qdstar::proto qdstar::storage qdstar::term qdstar::cli LABELS service)
target_include_directories(test_runner PRIVATE ${server_dir})

# Command line, with the Python standard library.
find_program(QDSTAR_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(QDSTAR_SYSTEM_PYTHON NAMES python3)
if(QDSTAR_SYSTEM_PYTHON)
  add_test(NAME qdstard_cli
    COMMAND ${QDSTAR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py $<TARGET_FILE:qdstard>
            ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
  set_tests_properties(qdstard_cli PROPERTIES LABELS service TIMEOUT 600)

  # Snapshots read the way users read them, when Debian's python3-h5py is there.
  execute_process(COMMAND ${QDSTAR_SYSTEM_PYTHON} -c "import h5py, numpy"
                  RESULT_VARIABLE qdstar_h5py_missing OUTPUT_QUIET ERROR_QUIET)
  if(qdstar_h5py_missing EQUAL 0)
    add_executable(service_write_snapshot write_snapshot_main.cpp)
    target_link_libraries(service_write_snapshot PRIVATE qdstar::warnings qdstar::options qdstar::storage)
    add_test(NAME snapshot_h5py
      COMMAND ${QDSTAR_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/h5py_read_snapshot.py
              $<TARGET_FILE:service_write_snapshot> ${CMAKE_CURRENT_BINARY_DIR}/h5py_work)
    set_tests_properties(snapshot_h5py PROPERTIES LABELS "service;unit")
  else()
    message(STATUS "python3-h5py not found: snapshot_h5py test skipped")
  endif()
endif()
