# qdstar_proto: C++ (and gRPC) code generated from proto/qdstar/v1/*.proto, so that includes read
# "qdstar/v1/scene.pb.h". Explicit add_custom_command (see shared/reference/ecosystem.md): the
# generated files keep their package path under ${QDSTAR_PROTO_GEN}.
find_package(Protobuf REQUIRED)           # module mode: Debian ships no protobuf config
find_package(gRPC CONFIG REQUIRED)

set(QDSTAR_PROTO_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${QDSTAR_PROTO_GEN})

# Messages only (no services): .pb.cc/.pb.h.
set(QDSTAR_PROTO_MESSAGES qdstar/v1/scene.proto)
# Files with services: also .grpc.pb.cc/.grpc.pb.h.
set(QDSTAR_PROTO_SERVICES qdstar/v1/service.proto)

set(qdstar_proto_sources)
foreach(file IN LISTS QDSTAR_PROTO_MESSAGES QDSTAR_PROTO_SERVICES)
  string(REGEX REPLACE "\\.proto$" "" stem ${file})
  set(outputs ${QDSTAR_PROTO_GEN}/${stem}.pb.cc ${QDSTAR_PROTO_GEN}/${stem}.pb.h)
  set(args --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${QDSTAR_PROTO_GEN})
  set(deps ${CMAKE_CURRENT_SOURCE_DIR}/${file} protobuf::protoc)
  if(file IN_LIST QDSTAR_PROTO_SERVICES)
    list(APPEND outputs ${QDSTAR_PROTO_GEN}/${stem}.grpc.pb.cc ${QDSTAR_PROTO_GEN}/${stem}.grpc.pb.h)
    list(APPEND args --grpc_out=${QDSTAR_PROTO_GEN}
                     --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>)
    list(APPEND deps gRPC::grpc_cpp_plugin)
  endif()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND protobuf::protoc ${args} ${file}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    DEPENDS ${deps}
    COMMENT "protoc ${file}"
    VERBATIM)
  list(APPEND qdstar_proto_sources ${outputs})
endforeach()

add_library(qdstar_proto STATIC ${qdstar_proto_sources})
add_library(qdstar::proto ALIAS qdstar_proto)
# SYSTEM: generated code is not held to the project's warning set, in this target or its users.
target_include_directories(qdstar_proto SYSTEM PUBLIC ${QDSTAR_PROTO_GEN})
target_link_libraries(qdstar_proto PUBLIC protobuf::libprotobuf PRIVATE qdstar::options)
if(QDSTAR_PROTO_SERVICES)
  target_link_libraries(qdstar_proto PUBLIC gRPC::grpc++)
endif()
