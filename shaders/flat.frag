#version 330 core
out vec4 frag_color;
void main() { frag_color = vec4(0.9, 0.88, 0.82, 1.0); }
