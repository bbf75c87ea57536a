# common/: what the engine, the server and the client share, one small target per folder, each with
# its own include directory (#include "term/duration.hpp"). Nothing here links the engine, protobuf or
# gRPC; results/ (plain result structs) is the one folder the engine itself uses.
foreach(dir cli term files hdf5 results)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
