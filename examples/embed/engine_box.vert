#version 450
// The example engine's own object (examples/embed/main.rs): a box from 36 indexed corners, no vertex
// buffer. Compiled with Tessera's shaders only because the example has no compiler of its own.

layout(push_constant) uniform Push {
    mat4 mvp;
} pc;

const vec3 CORNERS[8] = vec3[8](
    vec3(-1, -1, -1), vec3(1, -1, -1), vec3(1, 1, -1), vec3(-1, 1, -1),
    vec3(-1, -1, 1), vec3(1, -1, 1), vec3(1, 1, 1), vec3(-1, 1, 1));
const int INDICES[36] = int[36](
    0, 1, 2, 0, 2, 3,  4, 6, 5, 4, 7, 6,  0, 4, 5, 0, 5, 1,
    3, 2, 6, 3, 6, 7,  0, 3, 7, 0, 7, 4,  1, 5, 6, 1, 6, 2);

void main() {
    gl_Position = pc.mvp * vec4(CORNERS[INDICES[gl_VertexIndex]], 1.0);
}
