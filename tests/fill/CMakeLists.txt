holefill_test(fill_mincut_test SOURCES fill_mincut_test.cpp DEPS holefill::fill)
holefill_test(fill_flow_grid_test SOURCES flow_grid_test.cpp DEPS holefill::fill)
holefill_test(fill_holes_test SOURCES holes_test.cpp DEPS holefill::fill holefill::merge holefill::scan holefill::shapes)
holefill_test(fill_smooth_caps_test SOURCES smooth_caps_test.cpp
  DEPS holefill::fill holefill::merge holefill::scan holefill::shapes holefill::extract)
holefill_test(fill_caps_volume_phases_test SOURCES caps_volume_phases_test.cpp DEPS holefill::fill)
