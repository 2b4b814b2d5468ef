find_package(TBB REQUIRED)
texsal_add_module(saliency DEPS texsal::mesh texsal::texture TBB::tbb nlohmann_json::nlohmann_json)
