holefill_module(volume SOURCES volume.cpp hfv.cpp raw.cpp vri.cpp DEPS holefill::core)
