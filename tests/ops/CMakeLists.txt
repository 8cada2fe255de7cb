holefill_test(ops_test SOURCES ops_test.cpp DEPS holefill::ops)
holefill_test(ops_diffuse_test SOURCES diffuse_test.cpp DEPS holefill::ops holefill::extract holefill::mesh)
holefill_test(ops_recipe_file_test SOURCES recipe_file_test.cpp DEPS holefill::ops)
holefill_test(ops_diffuse_phases_test SOURCES diffuse_phases_test.cpp DEPS holefill::ops)
