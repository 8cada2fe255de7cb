holefill_test(mesh_marching_cubes_test SOURCES marching_cubes_test.cpp
  DEPS holefill::mesh holefill::shapes)
# The fan-fill tests read the bundled bun_zipper.ply with holefill::io.
holefill_test(mesh_topology_test SOURCES topology_test.cpp fill_fan_test.cpp test_meshes.cpp
  DEPS holefill::mesh holefill::io DATA FillFan.BunnyBecomesClosedManifold)
holefill_test(mesh_fair_test SOURCES fair_test.cpp DEPS holefill::mesh holefill::shapes)
holefill_test(mesh_fair_grid_test SOURCES fair_grid_test.cpp DEPS holefill::mesh)
