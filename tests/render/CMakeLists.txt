holefill_test(render_image_test SOURCES image_test.cpp DEPS holefill::render PNG::PNG)
holefill_test(render_mesh_test SOURCES render_mesh_test.cpp DEPS holefill::render)
