#!/usr/bin/env bash
# Builds a timing program against the headers and libraries of Pinocchio's pip wheel, twice:
# OUT/<name>-native (Pinocchio's templates compiled here with -O3 -march=native and the wheel's
# 16-byte Eigen alignment ABI: Pinocchio at its best) and OUT/<name>-wheel (the pip build as
# shipped: its precompiled algorithms, -O3 without -march=native).
# Usage: build.sh SOURCE.cpp OUT   Needs: pip install pin cmeel-eigen cmeel-urdfdom-headers; g++.
set -euo pipefail
src=$1 out=$2
name=$(basename "$src" .cpp)
prefix=$("$(dirname "$0")/prefix.sh")
defs="-DPINOCCHIO_WITH_URDFDOM -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0"
incs="-I$prefix/include -I$prefix/include/eigen3 -I$prefix/include/urdfdom_headers -I$prefix/include/urdfdom"
libs="-L$prefix/lib -Wl,-rpath,$prefix/lib -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -lboost_serialization"
g++ -std=c++17 -O3 -march=native -DNDEBUG -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1 $defs $incs \
  "$src" -o "$out/$name-native" $libs 2>/dev/null
g++ -std=c++17 -O3 -DNDEBUG -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION $defs $incs \
  "$src" -o "$out/$name-wheel" $libs 2>/dev/null
