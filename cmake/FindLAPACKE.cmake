# FindLAPACKE: the LAPACKE C interface, LAPACK and CBLAS.
# Tries a lapacke config package first; otherwise finds liblapacke (Debian's
# OpenBLAS exports no LAPACKE_* symbols, so liblapacke is needed) and
# OpenBLAS (for CBLAS and the LAPACK kernels), and creates
#   LAPACKE::LAPACKE  (links LAPACK and BLAS too), BLAS::CBLAS
find_package(lapacke CONFIG QUIET)
if(TARGET lapacke AND NOT TARGET LAPACKE::LAPACKE)
  add_library(LAPACKE::LAPACKE INTERFACE IMPORTED)
  set_target_properties(LAPACKE::LAPACKE PROPERTIES INTERFACE_LINK_LIBRARIES lapacke)
endif()
find_path(LAPACKE_INCLUDE_DIR lapacke.h)
find_path(CBLAS_INCLUDE_DIR cblas.h PATH_SUFFIXES openblas)
find_library(LAPACKE_LIBRARY lapacke)
find_library(OPENBLAS_LIBRARY NAMES openblas)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(LAPACKE
  REQUIRED_VARS LAPACKE_LIBRARY OPENBLAS_LIBRARY LAPACKE_INCLUDE_DIR CBLAS_INCLUDE_DIR)
if(LAPACKE_FOUND)
  if(NOT TARGET BLAS::CBLAS)
    add_library(BLAS::CBLAS UNKNOWN IMPORTED)
    set_target_properties(BLAS::CBLAS PROPERTIES
      IMPORTED_LOCATION "${OPENBLAS_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${CBLAS_INCLUDE_DIR}")
  endif()
  if(NOT TARGET LAPACKE::LAPACKE)
    add_library(LAPACKE::LAPACKE UNKNOWN IMPORTED)
    set_target_properties(LAPACKE::LAPACKE PROPERTIES
      IMPORTED_LOCATION "${LAPACKE_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${LAPACKE_INCLUDE_DIR}"
      INTERFACE_LINK_LIBRARIES BLAS::CBLAS)
  endif()
endif()
mark_as_advanced(LAPACKE_INCLUDE_DIR CBLAS_INCLUDE_DIR LAPACKE_LIBRARY OPENBLAS_LIBRARY)
