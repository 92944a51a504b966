# kdhd_drake_native: the compiled laws (C++17, Eigen, Pinocchio's headers, nanobind).
cmake_minimum_required(VERSION 3.18)
project(kdhd_drake_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.12 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Eigen (cmeel-eigen), Boost's headers (cmeel-boost) and Pinocchio's headers (libpinocchio) are
# build requirements, installed by cmeel under <site-packages>/cmeel.prefix. Pinocchio is used
# header-only (its templates compiled here), so the module links nothing of theirs.
execute_process(COMMAND "${Python_EXECUTABLE}" -c
                "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).resolve().parent.parent / 'cmeel.prefix')"
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE CMEEL_PREFIX RESULT_VARIABLE cmeel_found)
foreach(header Eigen/Dense boost/variant.hpp pinocchio/algorithm/crba.hpp)
  set(dirs "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3")
  find_path(found_${header} ${header} PATHS ${dirs} NO_DEFAULT_PATH)
  if(NOT found_${header})
    message(FATAL_ERROR "kdhd_drake_native: ${header} not found under ${CMEEL_PREFIX}/include: the build needs "
                        "cmeel-eigen, cmeel-boost and libpinocchio (native/pyproject.toml's build requirements)")
  endif()
endforeach()

nanobind_add_module(_laws NOMINSIZE src/module.cpp src/step.cpp src/serial.cpp)
target_include_directories(_laws SYSTEM PRIVATE "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3")
# Pinocchio's own compile definitions (from its pinocchio_headers target)
target_compile_definitions(_laws PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                           BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)
install(TARGETS _laws LIBRARY DESTINATION kdhd_drake_native)
