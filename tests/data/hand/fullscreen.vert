#version 450 core
// fullscreen.vert (hand baseline) - one triangle over the screen.

void main()
{
    int id = @VERTEX_ID@;
    vec2 p = vec2(float((id << 1) & 2), float(id & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
