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
qdstar_add_test(test_checkpoint_io SOURCES test_checkpoint_io.cpp
  LIBS qdstar::options qdstar::storage hdf5::hdf5 LABELS unit)
