# The decoupled 2.5D semantic trail map of thesis 5.3 (umwelt::trail): for now the reactive
# arc planner of 5.3.4; the pipeline's other parts join this library.
# Public headers: include/umwelt/trail/.
add_library(umwelt_trail SHARED planner.cpp)
umwelt_component(umwelt_trail trail)
target_link_libraries(umwelt_trail PUBLIC umwelt::umwelt PRIVATE umwelt_sim umwelt_warnings)
