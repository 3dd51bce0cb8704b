# LAMMPS CMake module of the DEMFEM package, for an in-tree build (PKG_DEMFEM=on).
# cmake/scripts/build-lammps.sh links this file into LAMMPS's
# cmake/Modules/Packages/ and src/DEMFEM to the checkout's src/DEMFEM.
# LAMMPS itself compiles src/DEMFEM/*.cpp; this adds the C core and its libraries.
enable_language(C)
get_filename_component(DEMFEM_SRC_DIR ${LAMMPS_SOURCE_DIR}/DEMFEM REALPATH)
include(${DEMFEM_SRC_DIR}/../../cmake/DEMFEMCommon.cmake)

file(GLOB DEMFEM_CORE_SOURCES CONFIGURE_DEPENDS ${DEMFEM_SRC_DIR}/core/*.c)
target_sources(lammps PRIVATE ${DEMFEM_CORE_SOURCES})
set_target_properties(lammps PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(lammps PRIVATE ${DEMFEM_SRC_DIR}/core ${CHOLMOD_INCLUDE_DIR} ${FFTW3_INCLUDE_DIR})
target_link_libraries(lammps PRIVATE ${CHOLMOD_LIBRARY} ${KLU_LIBRARY} ${FFTW3_LIBRARY})
if(OpenMP_C_FOUND)
  target_link_libraries(lammps PRIVATE OpenMP::OpenMP_C)
endif()

demfem_lammps_version_number(${LAMMPS_SOURCE_DIR}/version.h DEMFEM_LAMMPS_VERSION_NUMBER)
demfem_lammps_features(${LAMMPS_SOURCE_DIR} DEMFEM_LAMMPS_FEATURES)
target_compile_definitions(lammps PRIVATE LAMMPS_VERSION_NUMBER=${DEMFEM_LAMMPS_VERSION_NUMBER}
                           ${DEMFEM_LAMMPS_FEATURES})
