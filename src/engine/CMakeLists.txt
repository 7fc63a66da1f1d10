# The DEM engine: particles, contacts and their law, bins and neighbour
# lists, the kernels, the force sum, the integrator, walls, servo and the
# step. It knows nothing of configs, files or the protocol.
vt_module(engine
  DEPENDS base
  LIBRARIES Eigen3::Eigen
  SOURCES
    bins.cpp
    contact_kernel.cpp
    contacts.cpp
    energy_ledger.cpp
    force_sum.cpp
    fused_step.cpp
    integrator.cpp
    neighbor_list.cpp
    pair_loop_gathers.cpp
    particles.cpp
    periodic_cell.cpp
    servo.cpp
    simulation.cpp
    walls.cpp
)
# The second build of the pair loop, with hardware gathers, for specimens
# that do not fit in cache (contact_kernel.hpp, PairLoads). Later on the
# command line, so it overrides VT_ARCH's ^use_gather for this file.
if(VT_ARCH AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(pair_loop_gathers.cpp PROPERTIES COMPILE_OPTIONS
                              "-mtune-ctrl=use_gather_2parts,use_gather_4parts,use_gather")
endif()
