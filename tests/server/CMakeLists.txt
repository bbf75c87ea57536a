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

# The bad-input table: JobManager (server/jobs.cpp and the files it is split into) fed malformed requests directly, without workers.
if(TARGET qdstard)
  find_package(gRPC CONFIG REQUIRED)
  find_package(nlohmann_json CONFIG REQUIRED)
  qdstar_add_test(test_validation SOURCES test_validation.cpp ${PROJECT_SOURCE_DIR}/server/jobs.cpp
    ${PROJECT_SOURCE_DIR}/server/validation.cpp ${PROJECT_SOURCE_DIR}/server/sweeps.cpp ${PROJECT_SOURCE_DIR}/server/curve.cpp
    ${PROJECT_SOURCE_DIR}/server/scheduler.cpp ${PROJECT_SOURCE_DIR}/server/observer.cpp ${PROJECT_SOURCE_DIR}/server/hub.cpp
    ${PROJECT_SOURCE_DIR}/server/records.cpp ${PROJECT_SOURCE_DIR}/server/convert.cpp
    LIBS qdstar::options qdstar::engine qdstar::proto qdstar::storage gRPC::grpc++ nlohmann_json::nlohmann_json
         SQLite::SQLite3 LABELS unit)
  target_include_directories(test_validation PRIVATE ${PROJECT_SOURCE_DIR}/server)
  target_compile_definitions(test_validation PRIVATE QDSTAR_VERSION="test")
endif()
qdstar_add_test(test_particle_fields_io SOURCES test_particle_fields_io.cpp
  LIBS qdstar::options qdstar::engine qdstar::storage hdf5::hdf5 LABELS unit)
