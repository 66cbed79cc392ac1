// Placeholder translation unit so crownprep_render has a source until the renderer lands.
namespace crownprep::render {
int renderer_placeholder() { return 0; }
}
