# common/: what the server and the client share, one small target per folder, each with its own
# include directory (#include "term/duration.hpp"). Nothing here links the engine, protobuf or gRPC.
foreach(dir cli term files hdf5 results)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
