caslayout_layer(train caslayout_diffusion caslayout_relation caslayout_data)
# Only train/distributed.cpp includes mpi.h; OMPI/MPICH_SKIP_MPICXX keep the
# deprecated C++ bindings (and their warnings) out.
if(CASLAYOUT_WITH_MPI)
  target_link_libraries(caslayout_train PRIVATE MPI::MPI_CXX)
  target_compile_definitions(caslayout_train PRIVATE CASLAYOUT_WITH_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
