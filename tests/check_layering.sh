#!/usr/bin/env bash
# Fails when a layer includes a header it must not see (DESIGN.md architecture).
root=${1:-.}
bad=0
if grep -rnE '#include\s*[<"](GL/|GLFW/|epoxy/|imgui|glm/|render/|app/|backends/)' "$root/geometry"; then
    echo "geometry/ must not include GL, GLFW, epoxy, ImGui, glm, render/ or app/ headers"; bad=1
fi
if grep -rnE '#include\s*[<"](GLFW/|imgui|app/|backends/)' "$root/render"; then
    echo "render/ must not include GLFW, ImGui or app/ headers"; bad=1
fi
if grep -rnE '#include\s*[<"](GL/|GLFW/|epoxy/|imgui|glm/|render/|app/gui/)' "$root/app/case" "$root/app/cli"; then
    echo "app/case and app/cli must not include GL, window or GUI headers"; bad=1
fi
[ $bad -eq 0 ] && echo "layering ok"
exit $bad
