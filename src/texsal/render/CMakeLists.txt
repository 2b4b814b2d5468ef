# Pictures of meshes and their per-face maps (texsal render, and the figures of other commands):
# Embree ray casting from a perspective camera, textured / heat / blended shading. And the web
# viewer (texsal view): web/src/ bundled with the pinned three.js of web/package.json by esbuild
# (both installed into web/node_modules by scripts/setup), linked in as viewer_assets.cpp.
texsal_add_module(render DEPS texsal::mesh texsal::texture texsal::raycast texsal::util
                  PRIVATE_DEPS nlohmann_json::nlohmann_json PRIVATE_HEADERS viewer_assets.h)

set(web "${PROJECT_SOURCE_DIR}/web")
set(esbuild "${web}/node_modules/.bin/esbuild")
set(bundle "${CMAKE_CURRENT_BINARY_DIR}/viewer.bundle.js")
set(assets "${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp")
set(embed "${PROJECT_SOURCE_DIR}/cmake/EmbedViewer.cmake")
if(EXISTS "${esbuild}" AND EXISTS "${web}/node_modules/three/package.json")
  add_custom_command(
    OUTPUT "${bundle}"
    COMMAND "${esbuild}" src/viewer.js --bundle --minify --format=iife --target=es2020
            --legal-comments=inline --log-level=warning "--outfile=${bundle}"
    DEPENDS "${web}/src/viewer.js" "${web}/package-lock.json"
    WORKING_DIRECTORY "${web}"
    COMMENT "Bundling the web viewer (web/src/viewer.js + three.js)")
  add_custom_command(
    OUTPUT "${assets}"
    COMMAND "${CMAKE_COMMAND}" "-DTEMPLATE=${web}/src/viewer.html" "-DSCRIPT=${bundle}"
            "-DOUT=${assets}" -P "${embed}"
    DEPENDS "${bundle}" "${web}/src/viewer.html" "${embed}")
  set(TEXSAL_HAVE_VIEWER ON PARENT_SCOPE)
else()
  set(message "web/node_modules has no esbuild or three.js (scripts/setup installs them with npm): "
              "texsal view will say it was built without the viewer")
  if(TEXSAL_REQUIRE_VIEWER)
    message(FATAL_ERROR ${message})
  endif()
  message(WARNING ${message})
  add_custom_command(OUTPUT "${assets}" COMMAND "${CMAKE_COMMAND}" "-DOUT=${assets}" -P "${embed}"
                     DEPENDS "${embed}")
  set(TEXSAL_HAVE_VIEWER OFF PARENT_SCOPE)
endif()
target_sources(texsal_render PRIVATE "${assets}")
