# Settings shared by the stand-alone DEMFEM build (cmake/CMakeLists.txt) and the
# in-tree LAMMPS package module (cmake/lammps/DEMFEM.cmake).

# Third-party libraries of libdemfem (Debian: libsuitesparse-dev, libfftw3-dev).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(KLU_LIBRARY klu REQUIRED)
find_path(FFTW3_INCLUDE_DIR fftw3.h REQUIRED)
find_library(FFTW3_LIBRARY fftw3 REQUIRED)
# OpenMP's runtime API only (libdemfem has no parallel regions): CHOLMOD's threads are limited
# around its calls (core/demfem_threads.h); without OpenMP that guard compiles to nothing.
find_package(OpenMP COMPONENTS C)

# LAMMPS defines no numeric version macro; derive YYYYMMDD from version.h
# ("29 Sep 2021" -> 20210929) for guards where a version is the right test (API
# differences are tested on the headers instead: demfem_lammps_features below).
function(demfem_lammps_version_number version_h out_var)
  file(STRINGS ${version_h} line REGEX "define LAMMPS_VERSION ")
  if(NOT line MATCHES "\"([0-9]+) ([A-Za-z]+) ([0-9]+)\"")
    message(FATAL_ERROR "Cannot parse the LAMMPS version from ${version_h}")
  endif()
  set(day ${CMAKE_MATCH_1})
  set(year ${CMAKE_MATCH_3})
  set(months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  list(FIND months ${CMAKE_MATCH_2} month)
  if(month LESS 0)
    message(FATAL_ERROR "Unknown month '${CMAKE_MATCH_2}' in ${version_h}")
  endif()
  math(EXPR number "${year} * 10000 + (${month} + 1) * 100 + ${day}")
  set(${out_var} ${number} PARENT_SCOPE)
endfunction()

# API feature tests on the LAMMPS headers: demfem_lammps_features()
include(${CMAKE_CURRENT_LIST_DIR}/LAMMPSFeatures.cmake)
