cmake_minimum_required(VERSION 3.18)
project(impctl_kernel LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# the pin wheel's prefix (headers, libpinocchio_default, boost) in the interpreter's site-packages
execute_process(COMMAND "${Python_EXECUTABLE}" -c
  "import pathlib, pinocchio; p = pathlib.Path(pinocchio.__file__).resolve(); print(next(x for x in p.parents if x.name == 'cmeel.prefix'))"
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT EXISTS "${CMEEL_PREFIX}/include/pinocchio")
  message(FATAL_ERROR "pinocchio headers not found under the pin wheel's cmeel.prefix (${CMEEL_PREFIX})")
endif()
message(STATUS "pin wheel prefix: ${CMEEL_PREFIX}")

# numpy's C headers (numpy_math.cpp reads the float64 loops of np.tanh / np.exp from the ufuncs)
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
                OUTPUT_VARIABLE NUMPY_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "numpy's headers not found")
endif()

# every unit of src/ (headers + translation units that compile in parallel, each with only the heavy
# includes it needs: pinocchio/multibody.hpp, boost.python, nanobind)
file(GLOB KERNEL_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
nanobind_add_module(_impctl_kernel NB_STATIC NOMINSIZE ${KERNEL_SOURCES})
target_include_directories(_impctl_kernel SYSTEM PRIVATE "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3"
                           "${Python_INCLUDE_DIRS}" "${NUMPY_INCLUDE}")
target_compile_definitions(_impctl_kernel PRIVATE PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION BOOST_MPL_LIMIT_LIST_SIZE=30
                           BOOST_MPL_LIMIT_VECTOR_SIZE=30 BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS)
target_link_directories(_impctl_kernel PRIVATE "${CMEEL_PREFIX}/lib")
target_link_libraries(_impctl_kernel PRIVATE pinocchio_default "boost_python${Python_VERSION_MAJOR}${Python_VERSION_MINOR}")
set_target_properties(_impctl_kernel PROPERTIES BUILD_RPATH "${CMEEL_PREFIX}/lib" INSTALL_RPATH "${CMEEL_PREFIX}/lib")
install(TARGETS _impctl_kernel LIBRARY DESTINATION .)
