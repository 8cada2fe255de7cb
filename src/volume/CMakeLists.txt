holefill_module(volume SOURCES volume.cpp hfv.cpp raw.cpp DEPS holefill::core)
