#version 450 core
// scene.vert (hand baseline) - world position, normal and uv to the fragment stage.
#include "common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;

void main()
{
    v_world = in_position;
    v_normal = in_normal;
    v_uv = in_uv;
    gl_Position = @SCENE_MATRIX@ * vec4(in_position, 1.0);
}
