# The engine: standard library and OpenMP only. No gRPC, protobuf, SQLite or file I/O here.
foreach(dir core eos riemann neighbors sph gravity scene analysis sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
