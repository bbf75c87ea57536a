# qdstar_storage: snapshot and checkpoint files (HDF5 C API, GADGET-2 flavour, XDMF sidecar),
# summary.json, the on-disk body cache, SHA-256 and the SQLite job store (sqlite.cpp: the C API
# wrapper, migrations.cpp: the schema, store_rows.cpp + store.cpp + store_sweeps.cpp + store_users.cpp: the repository). Atomic files and
# the HDF5 plumbing come from common/ (qdstar::files, qdstar::hdf5).
# Depends on the engine's plain data types only; no protobuf or gRPC here.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)

add_library(qdstar_storage STATIC snapshot_writer.cpp summary.cpp checkpoint_io.cpp
  disk_body_cache.cpp sha256.cpp sqlite.cpp migrations.cpp store_rows.cpp store.cpp store_sweeps.cpp
  store_users.cpp)
add_library(qdstar::storage ALIAS qdstar_storage)
target_include_directories(qdstar_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_storage
  PUBLIC qdstar::options qdstar::sim qdstar::files qdstar::results_json nlohmann_json::nlohmann_json
  PRIVATE qdstar::warnings qdstar::hdf5 SQLite::SQLite3)
