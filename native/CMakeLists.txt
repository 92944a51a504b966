# kdhd_drake_native: the compiled laws (C++17, Eigen, Pinocchio's headers, nanobind).
cmake_minimum_required(VERSION 3.18)
project(kdhd_drake_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.12 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)
find_package(Threads REQUIRED)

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

# The law's sample and the arms' kinematics, once: in the bindings (_laws) and in the Franka's
# torque loop (_franka).
add_library(kdhd_laws STATIC src/step.cpp src/serial.cpp src/closed_chain.cpp)
set_target_properties(kdhd_laws PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(kdhd_laws SYSTEM PUBLIC "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3")
# Pinocchio's own compile definitions (from its pinocchio_headers target)
target_compile_definitions(kdhd_laws PUBLIC BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                           BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)

nanobind_add_module(_laws NOMINSIZE src/module.cpp)
target_link_libraries(_laws PRIVATE kdhd_laws)
install(TARGETS _laws LIBRARY DESTINATION kdhd_drake_native)

# The compiled law in libfranka's torque loop, on a C++ thread (kdhd-drake franka --loop cpp): built
# where pylibfranka is installed beside the build (a build requirement on Linux x86-64 with Python <
# 3.13, the wheels there are), linked against the libfranka of its wheel, compiled against
# libfranka's own headers at the wheel's version (third_party/libfranka, Apache-2.0). Found at run
# time beside it in site-packages ($ORIGIN/../pylibfranka).
execute_process(COMMAND "${Python_EXECUTABLE}" -c
                "import pathlib, pylibfranka; print(pathlib.Path(pylibfranka.__file__).resolve().parent)"
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE PYLIBFRANKA_DIR RESULT_VARIABLE pylibfranka_missing
                ERROR_QUIET)
find_file(LIBFRANKA_SO libfranka.so.0.21 PATHS "${PYLIBFRANKA_DIR}" NO_DEFAULT_PATH)
if(pylibfranka_missing EQUAL 0 AND LIBFRANKA_SO)
  message(STATUS "kdhd_drake_native: the Franka's C++ loop against ${LIBFRANKA_SO}")
  nanobind_add_module(_franka NOMINSIZE src/franka_loop.cpp)
  target_include_directories(_franka SYSTEM PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/third_party/libfranka/include")
  target_link_libraries(_franka PRIVATE kdhd_laws "${LIBFRANKA_SO}" Threads::Threads)
  target_link_options(_franka PRIVATE "-Wl,-rpath-link,${PYLIBFRANKA_DIR}/../pylibfranka.libs")
  set_target_properties(_franka PROPERTIES INSTALL_RPATH "$ORIGIN/../pylibfranka" BUILD_WITH_INSTALL_RPATH OFF)
  install(TARGETS _franka LIBRARY DESTINATION kdhd_drake_native)
else()
  message(STATUS "kdhd_drake_native: no pylibfranka beside the build: the Franka's C++ loop is not built")
endif()
