# FindMUMPS_seq: the sequential (no-MPI) build of MUMPS, double precision.
# Debian 12 ships it as libmumps-seq-dev without a CMake config or pkg-config
# file: the C headers are the common ones in /usr/include (dmumps_c.h), the
# MPI stub headers in /usr/include/mumps_seq, the libraries carry a _seq
# suffix (dmumps_seq, mumps_common_seq, pord_seq and the MPI stub
# mpiseq_seq).  Creates
#   MUMPS::dmumps_seq
# Do not link it into a process that also loads the MPI build (libdmumps).
find_path(MUMPS_SEQ_INCLUDE_DIR dmumps_c.h)
find_path(MUMPS_SEQ_MPI_INCLUDE_DIR mpi.h PATH_SUFFIXES mumps_seq NO_DEFAULT_PATH
          PATHS /usr/include /usr/local/include)
find_library(MUMPS_SEQ_DMUMPS_LIBRARY dmumps_seq)
find_library(MUMPS_SEQ_COMMON_LIBRARY mumps_common_seq)
find_library(MUMPS_SEQ_PORD_LIBRARY pord_seq)
find_library(MUMPS_SEQ_MPISEQ_LIBRARY mpiseq_seq)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(MUMPS_seq
  REQUIRED_VARS MUMPS_SEQ_DMUMPS_LIBRARY MUMPS_SEQ_COMMON_LIBRARY
                MUMPS_SEQ_MPISEQ_LIBRARY MUMPS_SEQ_INCLUDE_DIR
                MUMPS_SEQ_MPI_INCLUDE_DIR)
if(MUMPS_seq_FOUND AND NOT TARGET MUMPS::dmumps_seq)
  set(_pz_mumps_libs ${MUMPS_SEQ_COMMON_LIBRARY})
  if(MUMPS_SEQ_PORD_LIBRARY)
    list(APPEND _pz_mumps_libs ${MUMPS_SEQ_PORD_LIBRARY})
  endif()
  list(APPEND _pz_mumps_libs ${MUMPS_SEQ_MPISEQ_LIBRARY})
  add_library(MUMPS::dmumps_seq UNKNOWN IMPORTED)
  set_target_properties(MUMPS::dmumps_seq PROPERTIES
    IMPORTED_LOCATION "${MUMPS_SEQ_DMUMPS_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${MUMPS_SEQ_INCLUDE_DIR};${MUMPS_SEQ_MPI_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${_pz_mumps_libs}")
  unset(_pz_mumps_libs)
endif()
mark_as_advanced(MUMPS_SEQ_INCLUDE_DIR MUMPS_SEQ_MPI_INCLUDE_DIR
  MUMPS_SEQ_DMUMPS_LIBRARY MUMPS_SEQ_COMMON_LIBRARY MUMPS_SEQ_PORD_LIBRARY
  MUMPS_SEQ_MPISEQ_LIBRARY)
