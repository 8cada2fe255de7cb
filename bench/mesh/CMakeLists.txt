holefill_bench(bench_marching_cubes SOURCES bench_marching_cubes.cpp DEPS holefill::mesh)

# Optional comparison with VTK's flying edges (Debian: libvtk9-dev).
find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel FiltersCore)
if(VTK_FOUND)
  holefill_bench(bench_vtk_flying_edges SOURCES bench_vtk_flying_edges.cpp DEPS ${VTK_LIBRARIES})
  vtk_module_autoinit(TARGETS bench_vtk_flying_edges MODULES ${VTK_LIBRARIES})
  # VTK 9.1's vtkSMPTools.h does not compile as C++20 (template-id constructors).
  set_target_properties(bench_vtk_flying_edges PROPERTIES CXX_STANDARD 17)
endif()
holefill_bench(bench_fair SOURCES bench_fair.cpp DEPS holefill::mesh holefill::shapes)
