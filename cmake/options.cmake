# Warnings and build options as INTERFACE targets, linked PRIVATE by every target (no global flags).
add_library(qdstar_warnings INTERFACE)
add_library(qdstar::warnings ALIAS qdstar_warnings)
target_compile_options(qdstar_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion)

add_library(qdstar_options INTERFACE)
add_library(qdstar::options ALIAS qdstar_options)
target_compile_features(qdstar_options INTERFACE cxx_std_20)
if(QDSTAR_SANITIZE)
  target_compile_options(qdstar_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(qdstar_options INTERFACE -fsanitize=address,undefined)
endif()
