// roomlayout's point, line and blit shaders (render/gpu.rs).

const VIEW_COLORS: u32 = 32u;
const SLOT_COLORS: u32 = 960u;

struct Uniforms {
    clip_from_world: mat4x4<f32>,
    viewport_px: vec2<f32>,
    point_size_px: f32,
    min_confidence: f32,
    color_mode: u32,
    max_confidence: f32,
    _pad0: u32,
    _pad1: u32,
    view_colors: array<vec4<f32>, 32>,
    slot_colors: array<vec4<f32>, 960>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct PointIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
    @location(2) view_slot: vec2<u32>,
    @location(3) confidence: f32,
};

struct PointOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
    @location(1) corner: vec2<f32>,
};

fn confidence_color(confidence: f32) -> vec3<f32> {
    let t = clamp((confidence - 1.0) / max(u.max_confidence - 1.0, 1e-3), 0.0, 1.0);
    let low = vec3<f32>(0.27, 0.0, 0.33);
    let mid = vec3<f32>(0.13, 0.57, 0.55);
    let high = vec3<f32>(0.99, 0.91, 0.14);
    if (t < 0.5) {
        return mix(low, mid, t * 2.0);
    }
    return mix(mid, high, t * 2.0 - 1.0);
}

@vertex
fn vs_point(@builtin(vertex_index) vertex: u32, p: PointIn) -> PointOut {
    var corners = array<vec2<f32>, 4>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, 1.0));
    let corner = corners[vertex];
    var out: PointOut;
    out.corner = corner;
    var clip = u.clip_from_world * vec4<f32>(p.position, 1.0);
    if (p.confidence < u.min_confidence || clip.w <= 0.0) {
        // Outside the clip volume: the splat is dropped.
        out.clip = vec4<f32>(0.0, 0.0, 2.0, 1.0);
        out.color = vec4<f32>(0.0);
        return out;
    }
    clip.x = clip.x + corner.x * u.point_size_px / u.viewport_px.x * clip.w;
    clip.y = clip.y + corner.y * u.point_size_px / u.viewport_px.y * clip.w;
    out.clip = clip;
    var color = p.color;
    if (u.color_mode == 1u) {
        color = u.view_colors[min(p.view_slot.x, VIEW_COLORS - 1u)];
    } else if (u.color_mode == 2u) {
        color = u.slot_colors[min(p.view_slot.y, SLOT_COLORS - 1u)];
    } else if (u.color_mode == 3u) {
        color = vec4<f32>(confidence_color(p.confidence), 1.0);
    }
    out.color = color;
    return out;
}

@fragment
fn fs_point(in: PointOut) -> @location(0) vec4<f32> {
    if (dot(in.corner, in.corner) > 1.0) {
        discard;
    }
    return vec4<f32>(in.color.rgb, 1.0);
}

struct LineIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
};

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_line(l: LineIn) -> LineOut {
    var out: LineOut;
    out.clip = u.clip_from_world * vec4<f32>(l.position, 1.0);
    // Lines win depth ties with the surfaces they lie on.
    out.clip.z = out.clip.z - 2e-4 * out.clip.w;
    out.color = l.color;
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color.rgb, 1.0);
}
