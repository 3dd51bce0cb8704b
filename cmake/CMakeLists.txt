# DEMFEM: libdemfem (C11 core), its tests and tools, and -- given a LAMMPS
# source tree -- the LAMMPS plugin demfemplugin.so and the LAMMPS-side tests.
#
#   cmake -S cmake -B build [-D LAMMPS_SOURCE_DIR=<lammps>/src -D LAMMPS_BINARY_DIR=<lammps build>]
cmake_minimum_required(VERSION 3.16)
project(demfem VERSION 0.1 LANGUAGES C CXX)

get_filename_component(DEMFEM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(DEMFEM_CORE_DIR ${DEMFEM_ROOT}/src/DEMFEM/core)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(DEMFEM_SANITIZED_TESTS "Also build libdemfem and its C tests with AddressSanitizer and UBSan" ON)
option(DEMFEM_WERROR "Treat compiler warnings in libdemfem as errors" ON)

set(DEMFEM_C_WARNINGS -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes)
if(DEMFEM_WERROR)
  list(APPEND DEMFEM_C_WARNINGS -Werror)
endif()
set(DEMFEM_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)

# ---------------------------------------------------------------------------
# libdemfem: every .c file in src/DEMFEM/core
include(${CMAKE_CURRENT_SOURCE_DIR}/DEMFEMCommon.cmake)

file(GLOB DEMFEM_CORE_SOURCES CONFIGURE_DEPENDS ${DEMFEM_CORE_DIR}/*.c)
file(GLOB DEMFEM_CORE_TESTS CONFIGURE_DEPENDS ${DEMFEM_ROOT}/unittest/core/test_*.c)
enable_testing()
find_package(Threads REQUIRED)    # (the C tests that play several ranks by threads)

# demfem: the library; demfem_asan: the same sources under ASan/UBSan, for the C tests only.
# Each unittest/core/test_*.c is one program and one ctest test per variant
# (core.test_x, and core-asan.test_x).
set(variants demfem)
if(DEMFEM_SANITIZED_TESTS)
  list(APPEND variants demfem_asan)
endif()
foreach(lib ${variants})
  add_library(${lib} STATIC ${DEMFEM_CORE_SOURCES})
  target_include_directories(${lib} PUBLIC ${DEMFEM_CORE_DIR} ${CHOLMOD_INCLUDE_DIR} ${FFTW3_INCLUDE_DIR})
  target_link_libraries(${lib} PUBLIC ${CHOLMOD_LIBRARY} ${KLU_LIBRARY} ${FFTW3_LIBRARY} m)
  if(OpenMP_C_FOUND)
    target_link_libraries(${lib} PRIVATE OpenMP::OpenMP_C)
  endif()
  target_compile_options(${lib} PRIVATE ${DEMFEM_C_WARNINGS})
  set(label core)
  if(lib STREQUAL demfem_asan)
    target_compile_options(${lib} PUBLIC ${DEMFEM_SANITIZE_FLAGS})
    target_link_options(${lib} PUBLIC ${DEMFEM_SANITIZE_FLAGS})
    set(label core-asan)
  endif()
  foreach(src ${DEMFEM_CORE_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${label}_${name} ${src})
    target_link_libraries(${label}_${name} PRIVATE ${lib} Threads::Threads)
    target_compile_options(${label}_${name} PRIVATE ${DEMFEM_C_WARNINGS})
    add_test(NAME ${label}.${name} COMMAND ${label}_${name} WORKING_DIRECTORY ${DEMFEM_ROOT}/unittest/core)
    set_tests_properties(${label}.${name} PROPERTIES LABELS ${label})
  endforeach()
endforeach()

# A short libFuzzer run of the Gmsh reader on the kept corpus (unittest/fuzz/run_fuzz.sh)
find_program(DEMFEM_CLANG NAMES clang clang-14)
if(DEMFEM_CLANG)
  add_test(NAME fuzz.gmsh COMMAND sh ${DEMFEM_ROOT}/unittest/fuzz/run_fuzz.sh 20)
  set_tests_properties(fuzz.gmsh PROPERTIES LABELS fuzz ENVIRONMENT CLANG=${DEMFEM_CLANG})
endif()

# ---------------------------------------------------------------------------
# Command-line tools: each src/DEMFEM/tools/*.c is one program (demfem_fe.c -> demfem-fe)
file(GLOB DEMFEM_TOOLS CONFIGURE_DEPENDS ${DEMFEM_ROOT}/src/DEMFEM/tools/*.c)
foreach(src ${DEMFEM_TOOLS})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "_" "-" exe ${name})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE demfem)
  target_compile_options(${exe} PRIVATE ${DEMFEM_C_WARNINGS})
endforeach()

# ---------------------------------------------------------------------------
# LAMMPS side.  LAMMPS_SOURCE_DIR (the LAMMPS src/ directory) enables the plugin;
# LAMMPS_BINARY_DIR (a LAMMPS build without DEMFEM) is the host it is loaded into;
# DEMFEM_INTREE_BINARY_DIR (a LAMMPS build with PKG_DEMFEM=on) runs the LAMMPS tests.
set(LAMMPS_SOURCE_DIR "" CACHE PATH "LAMMPS src/ directory; enables demfemplugin.so")
set(LAMMPS_BINARY_DIR "" CACHE PATH "Build directory of the LAMMPS the plugin is loaded into")
set(DEMFEM_INTREE_BINARY_DIR "" CACHE PATH "Build directory of a LAMMPS with DEMFEM compiled in")
set(DEMFEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with numpy, for the Python tests")

if(LAMMPS_SOURCE_DIR)
  if(NOT EXISTS ${LAMMPS_SOURCE_DIR}/lammpsplugin.h)
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} has no lammpsplugin.h: not a LAMMPS src/ directory")
  endif()
  # The plugin must be compiled with the host's integer sizes and exception setting,
  # which change class layouts; read them from the host's CMake cache.
  set(LMP_LAMMPS_SIZES smallbig)
  set(LMP_LAMMPS_EXCEPTIONS ON)
  if(LAMMPS_BINARY_DIR)
    load_cache(${LAMMPS_BINARY_DIR} READ_WITH_PREFIX LMP_ LAMMPS_SIZES LAMMPS_EXCEPTIONS)
  endif()
  string(TOUPPER ${LMP_LAMMPS_SIZES} LMP_LAMMPS_SIZES)
  demfem_lammps_version_number(${LAMMPS_SOURCE_DIR}/version.h DEMFEM_LAMMPS_VERSION_NUMBER)
  message(STATUS "DEMFEM plugin for LAMMPS ${DEMFEM_LAMMPS_VERSION_NUMBER} (LAMMPS_${LMP_LAMMPS_SIZES}, exceptions ${LMP_LAMMPS_EXCEPTIONS})")

  set(MPI_CXX_SKIP_MPICXX TRUE)
  find_package(MPI REQUIRED COMPONENTS CXX)
  file(GLOB DEMFEM_STYLE_SOURCES CONFIGURE_DEPENDS ${DEMFEM_ROOT}/src/DEMFEM/*.cpp)
  add_library(demfemplugin MODULE ${DEMFEM_ROOT}/src/DEMFEM/plugin/demfemplugin.cpp ${DEMFEM_STYLE_SOURCES})
  # LAMMPS since 2025 refuses C++ older than 17 (lmptype.h); the DEMFEM sources compile as both.
  set(DEMFEM_PLUGIN_CXX_STANDARD 11)
  file(STRINGS ${LAMMPS_SOURCE_DIR}/lmptype.h DEMFEM_LMP_CXX17 REGEX "requires a C\\+\\+17")
  if(DEMFEM_LMP_CXX17)
    set(DEMFEM_PLUGIN_CXX_STANDARD 17)
  endif()
  set_target_properties(demfemplugin PROPERTIES PREFIX "" SUFFIX ".so"
                        CXX_STANDARD ${DEMFEM_PLUGIN_CXX_STANDARD} CXX_STANDARD_REQUIRED ON)
  target_include_directories(demfemplugin PRIVATE ${DEMFEM_ROOT}/src/DEMFEM ${LAMMPS_SOURCE_DIR})
  demfem_lammps_features(${LAMMPS_SOURCE_DIR} DEMFEM_LAMMPS_FEATURES)
  target_compile_definitions(demfemplugin PRIVATE LAMMPS_${LMP_LAMMPS_SIZES}
                             LAMMPS_VERSION_NUMBER=${DEMFEM_LAMMPS_VERSION_NUMBER}
                             ${DEMFEM_LAMMPS_FEATURES})
  if(LMP_LAMMPS_EXCEPTIONS)
    target_compile_definitions(demfemplugin PRIVATE LAMMPS_EXCEPTIONS)
  endif()
  target_link_libraries(demfemplugin PRIVATE demfem MPI::MPI_CXX)

  # Generate the plugin's style list from the style headers, as LAMMPS's
  # RegisterStyles does for the in-tree build.
  file(GLOB DEMFEM_STYLE_HEADERS CONFIGURE_DEPENDS ${DEMFEM_ROOT}/src/DEMFEM/*.h)
  set(includes "")
  set(styles "")
  foreach(hdr ${DEMFEM_STYLE_HEADERS})
    file(STRINGS ${hdr} lines REGEX "^(Pair|Fix|Compute)Style\\(")
    foreach(line ${lines})
      if(line MATCHES "^(Pair|Fix|Compute)Style\\(([^,]+),([^)]+)\\)")
        string(TOUPPER ${CMAKE_MATCH_1} kind)
        string(STRIP "${CMAKE_MATCH_2}" key)
        string(STRIP "${CMAKE_MATCH_3}" class)
        get_filename_component(hname ${hdr} NAME)
        string(APPEND includes "#include \"${hname}\"\n")
        string(APPEND styles "  DEMFEM_${kind}(\"${key}\", ${class}) \\\n")
      endif()
    endforeach()
  endforeach()
  file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/generated/demfem_plugin_styles.h CONTENT
       "// generated by cmake/CMakeLists.txt from the style headers in src/DEMFEM\n${includes}#define DEMFEM_PLUGIN_STYLES \\\n${styles}\n")
  target_include_directories(demfemplugin PRIVATE ${CMAKE_BINARY_DIR}/generated)
endif()

# The documentation: every doc/src/*.rst page built by Sphinx with warnings as errors
# (doc/conf.py), fresh each time (-E: a cached page would hide its warnings), into the build
# tree.  Without sphinx-build the test fails and says what to install.
find_program(DEMFEM_SPHINX_BUILD sphinx-build)
if(DEMFEM_SPHINX_BUILD)
  add_test(NAME docs.html
           COMMAND ${DEMFEM_SPHINX_BUILD} -W --keep-going -E -q -b html -c ${DEMFEM_ROOT}/doc
                   ${DEMFEM_ROOT}/doc/src ${CMAKE_BINARY_DIR}/doc/html)
else()
  add_test(NAME docs.html COMMAND sh -c "echo 'sphinx-build not found: install python3-sphinx'; exit 1")
endif()
set_tests_properties(docs.html PROPERTIES LABELS docs)

# Environment of every test that runs LAMMPS.
if(DEMFEM_INTREE_BINARY_DIR)
  get_filename_component(LAMMPS_PYTHON_DIR ${LAMMPS_SOURCE_DIR}/../python ABSOLUTE)
  find_program(MPIEXEC_EXECUTABLE NAMES mpirun mpiexec REQUIRED)
  set(DEMFEM_TEST_ENV
    DEMFEM_ROOT=${DEMFEM_ROOT}
    DEMFEM_LMP=${DEMFEM_INTREE_BINARY_DIR}/lmp
    DEMFEM_PRISTINE_LMP=${LAMMPS_BINARY_DIR}/lmp
    DEMFEM_PRISTINE_LIB_DIR=${LAMMPS_BINARY_DIR}
    DEMFEM_PLUGIN=$<TARGET_FILE:demfemplugin>
    DEMFEM_FE=${CMAKE_BINARY_DIR}/demfem-fe
    "DEMFEM_MPIRUN=${MPIEXEC_EXECUTABLE} --oversubscribe"
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
    PYTHONPATH=${LAMMPS_PYTHON_DIR}:${DEMFEM_ROOT}/unittest/python
    LD_LIBRARY_PATH=${DEMFEM_INTREE_BINARY_DIR}
    DEMFEM_REQUIRE_DEMFEM=1
    PYTHONDONTWRITEBYTECODE=1)

  # Python tests: each unittest/python/test_*.py is one ctest test
  file(GLOB DEMFEM_PYTHON_TESTS CONFIGURE_DEPENDS ${DEMFEM_ROOT}/unittest/python/test_*.py)
  foreach(src ${DEMFEM_PYTHON_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME python.${name} COMMAND ${DEMFEM_PYTHON} ${src})
    set_tests_properties(python.${name} PROPERTIES LABELS python ENVIRONMENT "${DEMFEM_TEST_ENV}"
                         WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  endforeach()

  # LAMMPS unittest framework: every unittest/force-styles/tests/*.yaml through test_pair_style
  # of the in-tree build and, where the host's harness loads plugins from LAMMPS_PLUGIN_PATH
  # before it checks the prerequisite styles (so not the 29 Sep 2021 one), through the pristine
  # build's with the plugin.  The harness skips a test whose styles are missing: a skipped
  # 'plain' (which includes the restart) is a failure here.
  # test_pair_style of a LAMMPS build: in unittest/force-styles (2021) or at the top (2026)
  function(demfem_harness bindir out)
    set(${out} ${bindir}/test_pair_style PARENT_SCOPE)
    if(EXISTS ${bindir}/unittest/force-styles/test_pair_style)
      set(${out} ${bindir}/unittest/force-styles/test_pair_style PARENT_SCOPE)
    endif()
  endfunction()
  demfem_harness(${DEMFEM_INTREE_BINARY_DIR} DEMFEM_INTREE_HARNESS)
  demfem_harness(${LAMMPS_BINARY_DIR} DEMFEM_PLUGIN_HARNESS)
  file(STRINGS ${LAMMPS_SOURCE_DIR}/PLUGIN/plugin.cpp DEMFEM_HARNESS_AUTOLOAD REGEX LAMMPS_PLUGIN_PATH)
  set(DEMFEM_PLUGIN_TEST_ENV ${DEMFEM_TEST_ENV})
  list(FILTER DEMFEM_PLUGIN_TEST_ENV EXCLUDE REGEX "^LD_LIBRARY_PATH=")
  list(APPEND DEMFEM_PLUGIN_TEST_ENV LD_LIBRARY_PATH=${LAMMPS_BINARY_DIR}
       LAMMPS_PLUGIN_PATH=$<TARGET_FILE_DIR:demfemplugin>)
  file(GLOB DEMFEM_YAML_TESTS CONFIGURE_DEPENDS ${DEMFEM_ROOT}/unittest/force-styles/tests/*.yaml)
  # (each in a directory of its own: the harness writes its restart and data files to the
  # working directory under fixed names, so the two runs of a YAML file must not share one)
  foreach(src ${DEMFEM_YAML_TESTS})
    get_filename_component(name ${src} NAME_WE)
    file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/force-styles/${name})
    add_test(NAME force-styles.${name}
             COMMAND ${DEMFEM_INTREE_HARNESS} ${src})
    set_tests_properties(force-styles.${name} PROPERTIES LABELS force-styles ENVIRONMENT "${DEMFEM_TEST_ENV}"
                         WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/force-styles/${name}
                         FAIL_REGULAR_EXPRESSION "SKIPPED \\] PairStyle.plain")
    if(DEMFEM_HARNESS_AUTOLOAD AND EXISTS ${DEMFEM_PLUGIN_HARNESS})
      file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/force-styles-plugin/${name})
      add_test(NAME force-styles-plugin.${name} COMMAND ${DEMFEM_PLUGIN_HARNESS} ${src})
      set_tests_properties(force-styles-plugin.${name} PROPERTIES LABELS force-styles
                           ENVIRONMENT "${DEMFEM_PLUGIN_TEST_ENV}"
                           WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/force-styles-plugin/${name}
                           FAIL_REGULAR_EXPRESSION "SKIPPED \\] PairStyle.plain")
    endif()
  endforeach()

  # Examples: each examples/*/test.sh runs that example in a short form and checks its numbers
  file(GLOB DEMFEM_EXAMPLE_TESTS CONFIGURE_DEPENDS ${DEMFEM_ROOT}/examples/*/test.sh)
  foreach(src ${DEMFEM_EXAMPLE_TESTS})
    get_filename_component(dir ${src} DIRECTORY)
    get_filename_component(name ${dir} NAME)
    # run in the build tree, so that outputs never land in the checkout
    file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/examples/${name})
    add_test(NAME examples.${name} COMMAND bash ${src} WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/examples/${name})
    set_tests_properties(examples.${name} PROPERTIES LABELS examples ENVIRONMENT "${DEMFEM_TEST_ENV}")
  endforeach()
  # examples/coupled-wave has three more tests: the spurious heating after an impact, the
  # energy balance with a displacement bc on nodes inside the blended overlap (a regression),
  # and the bridging-scale kernel against the absorbing band on a 1d chain (Python only)
  foreach(extra impact bc_in_blend bsm_eval)
    string(REPLACE "_" "-" tname ${extra})
    file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/examples/coupled-wave-${tname})
    add_test(NAME examples.coupled-wave-${tname}
             COMMAND bash ${DEMFEM_ROOT}/examples/coupled-wave/test_${extra}.sh
             WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/examples/coupled-wave-${tname})
    set_tests_properties(examples.coupled-wave-${tname} PROPERTIES LABELS examples
                         ENVIRONMENT "${DEMFEM_TEST_ENV}")
  endforeach()
endif()
