holefill_module(bricks SOURCES bricks.cpp
  DEPS holefill::pipeline $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
