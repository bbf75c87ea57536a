# common/: what the engine, the server and the client share, with no engine code in it.
foreach(dir results)
  add_subdirectory(${dir})
endforeach()
