# Storage tests of the service: the SQLite job store, checkpoint files, the on-disk body cache and
# SHA-256. Only configured when the storage library is built (with the server).
if(NOT TARGET qdstar_storage)
  return()
endif()

find_package(SQLite3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)

qdstar_add_test(test_store SOURCES test_store.cpp
  LIBS qdstar::options qdstar::storage SQLite::SQLite3 Threads::Threads LABELS unit)
qdstar_add_test(test_sqlite SOURCES test_sqlite.cpp LIBS qdstar::options qdstar::storage LABELS unit)
qdstar_add_test(test_checkpoint_io SOURCES test_checkpoint_io.cpp
  LIBS qdstar::options qdstar::storage hdf5::hdf5 LABELS unit)

# The job manager (server/jobs.cpp and the files it is split into) in-process, without the gRPC layer:
# the bad-input table (test_validation.cpp: malformed requests, without workers) and the faults found
# under test (test_faults.cpp, with workers where a job must run), users and ownership (test_auth.cpp),
# a job's reports through files (test_sink.cpp).
if(TARGET qdstard)
  find_package(gRPC CONFIG REQUIRED)
  find_package(nlohmann_json CONFIG REQUIRED)
  set(manager_dir ${PROJECT_SOURCE_DIR}/server)
  foreach(name test_validation test_faults test_auth test_sink)
    qdstar_add_test(${name} SOURCES ${name}.cpp ${manager_dir}/jobs.cpp ${manager_dir}/validation.cpp ${manager_dir}/auth.cpp ${manager_dir}/limits.cpp ${manager_dir}/metrics.cpp
      ${manager_dir}/sweeps.cpp ${manager_dir}/curve.cpp ${manager_dir}/scheduler.cpp ${manager_dir}/attempt.cpp ${manager_dir}/observer.cpp ${manager_dir}/sink.cpp ${manager_dir}/folder_watch.cpp ${manager_dir}/slurm.cpp ${manager_dir}/work.cpp ${manager_dir}/runner.cpp ${manager_dir}/progress.cpp
      ${manager_dir}/hub.cpp ${manager_dir}/records.cpp ${manager_dir}/convert.cpp ${manager_dir}/json_check.cpp
      LIBS qdstar::options qdstar::engine qdstar::proto qdstar::storage qdstar::cli qdstar::term gRPC::grpc++ nlohmann_json::nlohmann_json qdstar::civetweb
           SQLite::SQLite3 LABELS unit)
    target_include_directories(${name} PRIVATE ${manager_dir})
    target_compile_definitions(${name} PRIVATE QDSTAR_VERSION="test")
  endforeach()
endif()
qdstar_add_test(test_particle_fields_io SOURCES test_particle_fields_io.cpp
  LIBS qdstar::options qdstar::engine qdstar::storage hdf5::hdf5 LABELS unit)
