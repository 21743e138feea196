#version 450
// Flat-coloured wireframe (drawn with polygonMode LINE), alone or over the shaded image.
// Its geometry stages are the NM_WIRE variants, which pass nothing on.
#include "common.glsl"

layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(frame.wire_color.rgb, 1.0);
}
