texsal_add_module(mesh
  DEPS Eigen3::Eigen texsal::util
  PRIVATE_DEPS tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF PkgConfig::STB nlohmann_json::nlohmann_json
               Threads::Threads)
