# Settings shared by the stand-alone DEMFEM build (cmake/CMakeLists.txt) and the
# in-tree LAMMPS package module (cmake/lammps/DEMFEM.cmake).

# Third-party libraries of libdemfem (Debian: libsuitesparse-dev, libfftw3-dev).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_path(FFTW3_INCLUDE_DIR fftw3.h REQUIRED)
find_library(FFTW3_LIBRARY fftw3 REQUIRED)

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

# API features of the LAMMPS headers that the C++ styles depend on, read from the headers
# themselves: the release that first carried an API change is not always known, so a
# feature test is used where a version guard would be a guess.  Sets out_var to a list of
# compile definitions (cmake/scripts/check-current-lammps.sh applies the same tests):
#   DEMFEM_HAVE_GET_REGION_BY_ID     Domain::get_region_by_id() (region lookup refactor, 2022)
#   DEMFEM_HAVE_NEIGHBOR_ADD_REQUEST Neighbor::add_request() (neighbor request refactor, 2022)
#   DEMFEM_HAVE_TRANSFER_HISTORY_IJ  Pair::transfer_history(double *, double *, int, int) (2023)
function(demfem_lammps_features src_dir out_var)
  set(defs "")
  foreach(test "domain.h:get_region_by_id(:DEMFEM_HAVE_GET_REGION_BY_ID"
               "neighbor.h:add_request(:DEMFEM_HAVE_NEIGHBOR_ADD_REQUEST"
               "pair.h:transfer_history(double *, double *, int, int):DEMFEM_HAVE_TRANSFER_HISTORY_IJ")
    string(REPLACE ":" ";" test "${test}")
    list(GET test 0 header)
    list(GET test 1 token)
    list(GET test 2 macro)
    file(READ ${src_dir}/${header} text)
    string(FIND "${text}" "${token}" pos)
    if(pos GREATER -1)
      list(APPEND defs ${macro})
    endif()
  endforeach()
  set(${out_var} ${defs} PARENT_SCOPE)
endfunction()
