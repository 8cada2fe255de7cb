holefill_bench(view_bench SOURCES view_bench.cpp DEPS holefill::web holefill::view holefill::synth PkgConfig::HTTPLIB)
