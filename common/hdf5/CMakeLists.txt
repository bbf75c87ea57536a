# qdstar::hdf5: the HDF5 C API plumbing of the server's storage and the client's render (header only).
# Skipped when HDF5 is not installed (an engine-only build).
find_package(HDF5 QUIET COMPONENTS C)
if(NOT HDF5_FOUND)
  return()
endif()
add_library(qdstar_hdf5 INTERFACE)
add_library(qdstar::hdf5 ALIAS qdstar_hdf5)
target_include_directories(qdstar_hdf5 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_hdf5 INTERFACE hdf5::hdf5)
