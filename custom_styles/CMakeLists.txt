# silo-lmp custom LAMMPS styles, built as one LAMMPS plugin (silolmpplugin.so).
#
# Two ways to build (see custom_styles/README.md):
#  * against the PyPI `lammps` wheel (what `pip install .` does): the wheel's
#    CMake package config is broken, so headers and liblammps are located with
#    cmake/locate_wheel.py;  -DSILO_USE_WHEEL=ON (default under pip).
#  * against any LAMMPS installed with the PLUGIN package:
#    find_package(LAMMPS) -- cmake -S custom_styles -B build -DLAMMPS_DIR=...
cmake_minimum_required(VERSION 3.16)
project(silo_lmp_styles LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

if(DEFINED SKBUILD)
  set(_silo_wheel_default ON)
else()
  set(_silo_wheel_default OFF)
endif()
option(SILO_USE_WHEEL "Build against the PyPI lammps wheel found by Python" ${_silo_wheel_default})

set(SILO_STYLES
  pair_gran_wca.cpp
  fix_silo_recycle.cpp
  command_silo_recycle.cpp
  silo_plugin.cpp)

add_library(silolmpplugin MODULE ${SILO_STYLES})
set_target_properties(silolmpplugin PROPERTIES PREFIX "" SUFFIX ".so" OUTPUT_NAME silolmpplugin)
target_compile_definitions(silolmpplugin PRIVATE LAMMPS_SMALLBIG)

# LAMMPS version as "YYYY.M.D[.update]" (new CMake configs) or "YYYYMMDD" (older
# ones) -> the version string LAMMPS reports ("22 Jul 2025") and YYYYMMDD number.
function(silo_lammps_version numeric outstring outnumber)
  if(numeric MATCHES "^([0-9][0-9][0-9][0-9])([0-9][0-9])([0-9][0-9])$")
    set(_year ${CMAKE_MATCH_1})
    set(_month ${CMAKE_MATCH_2})
    set(_day ${CMAKE_MATCH_3})
  elseif(numeric MATCHES "^([0-9]+)\\.([0-9]+)\\.([0-9]+)")
    set(_year ${CMAKE_MATCH_1})
    set(_month ${CMAKE_MATCH_2})
    set(_day ${CMAKE_MATCH_3})
  else()
    message(FATAL_ERROR "silo-lmp: cannot parse LAMMPS version '${numeric}'; "
                        "pass -DSILO_LAMMPS_VERSION_STRING='22 Jul 2025' (what LAMMPS prints)")
  endif()
  set(_names Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  math(EXPR _mi "${_month} - 1")
  list(GET _names ${_mi} _mon)
  math(EXPR _d "${_day} + 0")
  math(EXPR _num "${_year} * 10000 + ${_month} * 100 + ${_day}")
  set(${outstring} "${_d} ${_mon} ${_year}" PARENT_SCOPE)
  set(${outnumber} "${_num}" PARENT_SCOPE)
endfunction()

if(SILO_USE_WHEEL)
  find_package(Python COMPONENTS Interpreter REQUIRED)
  execute_process(
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/locate_wheel.py
    OUTPUT_VARIABLE _wheel_out RESULT_VARIABLE _wheel_rc ERROR_VARIABLE _wheel_err)
  if(NOT _wheel_rc EQUAL 0)
    message(FATAL_ERROR "silo-lmp: cannot locate the lammps/mpich wheels: ${_wheel_err}")
  endif()
  string(REPLACE "\n" ";" _lines "${_wheel_out}")
  foreach(_line IN LISTS _lines)
    if(_line MATCHES "^([A-Z_]+)=(.*)$")
      set(SILO_${CMAKE_MATCH_1} "${CMAKE_MATCH_2}")
    endif()
  endforeach()
  message(STATUS "silo-lmp: building against the lammps wheel ${SILO_LAMMPS_VERSION} "
                 "(${SILO_LAMMPS_INCLUDE})")
  target_include_directories(silolmpplugin PRIVATE ${SILO_LAMMPS_INCLUDE} ${SILO_MPI_INCLUDE})
  target_link_libraries(silolmpplugin PRIVATE ${SILO_LAMMPS_LIBRARY})
  target_link_options(silolmpplugin PRIVATE "-Wl,-rpath-link,${SILO_MPI_LIBDIR}")
  silo_lammps_version("${SILO_LAMMPS_VERSION}" _vstring SILO_LAMMPS_VERSION_NUMBER)
else()
  find_package(LAMMPS REQUIRED)
  find_package(MPI QUIET COMPONENTS CXX)
  target_link_libraries(silolmpplugin PRIVATE LAMMPS::lammps)
  # an installed LAMMPS exports <prefix>/include; its headers live in include/lammps
  get_target_property(_incs LAMMPS::lammps INTERFACE_INCLUDE_DIRECTORIES)
  foreach(_inc IN LISTS _incs)
    if(EXISTS "${_inc}/lammps/pair.h")
      target_include_directories(silolmpplugin PRIVATE "${_inc}/lammps")
    endif()
  endforeach()
  if(LAMMPS_SOURCE_DIR)
    target_include_directories(silolmpplugin PRIVATE ${LAMMPS_SOURCE_DIR})
  endif()
  if(MPI_CXX_FOUND)
    target_link_libraries(silolmpplugin PRIVATE MPI::MPI_CXX)
  endif()
  silo_lammps_version("${LAMMPS_VERSION}" _vstring SILO_LAMMPS_VERSION_NUMBER)
endif()

if(NOT SILO_LAMMPS_VERSION_STRING)
  set(SILO_LAMMPS_VERSION_STRING "${_vstring}")
endif()
message(STATUS "silo-lmp: plugin built for LAMMPS '${SILO_LAMMPS_VERSION_STRING}' (${SILO_LAMMPS_VERSION_NUMBER})")
target_compile_definitions(silolmpplugin PRIVATE
  "SILO_LAMMPS_VERSION=\"${SILO_LAMMPS_VERSION_STRING}\""
  "SILO_LAMMPS_VERSION_NUMBER=${SILO_LAMMPS_VERSION_NUMBER}")

if(NOT SILO_PLUGIN_INSTALL_DIR)
  if(DEFINED SKBUILD)
    set(SILO_PLUGIN_INSTALL_DIR silo_lmp/plugins)
  else()
    set(SILO_PLUGIN_INSTALL_DIR lib/lammps/plugins)
  endif()
endif()
install(TARGETS silolmpplugin LIBRARY DESTINATION ${SILO_PLUGIN_INSTALL_DIR})
