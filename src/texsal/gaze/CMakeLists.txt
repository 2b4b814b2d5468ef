texsal_add_module(gaze DEPS texsal::raycast nlohmann_json::nlohmann_json)
