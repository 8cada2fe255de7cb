holefill_module(fill SOURCES fill_mincut.cpp holes.cpp DEPS holefill::volume)
