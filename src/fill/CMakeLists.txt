holefill_module(fill SOURCES fill_mincut.cpp DEPS holefill::volume)
