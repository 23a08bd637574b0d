// Spatial algebra (Featherstone 2008, ch. 2), angular part first. Mirrors src/reference/spatial.rs.

struct Motion { ang: vec3<f32>, lin: vec3<f32> }
struct Force { ang: vec3<f32>, lin: vec3<f32> }
// Plucker transform A -> B: rot = E (A coords -> B coords), pos = r (B origin in A coords).
struct Xform { rot: mat3x3<f32>, pos: vec3<f32> }
// Symmetric 6x6 inertia [[a, b], [b^T, c]].
struct ArtInertia { a: mat3x3<f32>, b: mat3x3<f32>, c: mat3x3<f32> }

fn motion_zero() -> Motion { return Motion(vec3<f32>(0.0), vec3<f32>(0.0)); }
fn force_zero() -> Force { return Force(vec3<f32>(0.0), vec3<f32>(0.0)); }
fn motion_add(a: Motion, b: Motion) -> Motion { return Motion(a.ang + b.ang, a.lin + b.lin); }
fn force_add(a: Force, b: Force) -> Force { return Force(a.ang + b.ang, a.lin + b.lin); }
fn motion_scale(a: Motion, s: f32) -> Motion { return Motion(a.ang * s, a.lin * s); }
fn force_scale(a: Force, s: f32) -> Force { return Force(a.ang * s, a.lin * s); }

// v x_m m = (w x m_w, w x m_v + v x m_w)
fn cross_motion(v: Motion, m: Motion) -> Motion {
    return Motion(cross(v.ang, m.ang), cross(v.ang, m.lin) + cross(v.lin, m.ang));
}
// v x* f = (w x n + v x f, w x f)
fn cross_force(v: Motion, f: Force) -> Force {
    return Force(cross(v.ang, f.ang) + cross(v.lin, f.lin), cross(v.ang, f.lin));
}
fn motion_dot(m: Motion, f: Force) -> f32 { return dot(m.ang, f.ang) + dot(m.lin, f.lin); }

// X m = (E w, E (v - r x w))
fn xform_motion(x: Xform, m: Motion) -> Motion {
    return Motion(x.rot * m.ang, x.rot * (m.lin - cross(x.pos, m.ang)));
}
// X^T f = (E^T n + r x E^T f, E^T f)
fn xform_inv_force(x: Xform, f: Force) -> Force {
    let et = transpose(x.rot);
    let lin = et * f.lin;
    return Force(et * f.ang + cross(x.pos, lin), lin);
}

fn skew(r: vec3<f32>) -> mat3x3<f32> {
    // columns of [r]x
    return mat3x3<f32>(vec3<f32>(0.0, r.z, -r.y), vec3<f32>(-r.z, 0.0, r.x), vec3<f32>(r.y, -r.x, 0.0));
}

fn outer(a: vec3<f32>, b: vec3<f32>) -> mat3x3<f32> {
    return mat3x3<f32>(a * b.x, a * b.y, a * b.z);
}

// Rigid inertia (m, h, I_o) as an articulated inertia.
fn rigid_to_art(b: Body) -> ArtInertia {
    return ArtInertia(b.inertia_o, skew(b.h), mat3x3<f32>(vec3<f32>(b.mass, 0.0, 0.0), vec3<f32>(0.0, b.mass, 0.0), vec3<f32>(0.0, 0.0, b.mass)));
}
// I v = (I_o w + h x v, m v - h x w)
fn rigid_mul(b: Body, m: Motion) -> Force {
    return Force(b.inertia_o * m.ang + cross(b.h, m.lin), m.lin * b.mass - cross(b.h, m.ang));
}
fn art_mul(i: ArtInertia, m: Motion) -> Force {
    return Force(i.a * m.ang + i.b * m.lin, transpose(i.b) * m.ang + i.c * m.lin);
}
fn art_add(x: ArtInertia, y: ArtInertia) -> ArtInertia {
    return ArtInertia(x.a + y.a, x.b + y.b, x.c + y.c);
}
// I - u u^T / d
fn art_sub_outer(i: ArtInertia, u: Force, d_inv: f32) -> ArtInertia {
    let ua = u.ang * d_inv;
    let ul = u.lin * d_inv;
    return ArtInertia(i.a - outer(ua, u.ang), i.b - outer(ua, u.lin), i.c - outer(ul, u.lin));
}
// X^T I X: an inertia in B coordinates expressed in A coordinates.
fn art_to_parent(i: ArtInertia, x: Xform) -> ArtInertia {
    let et = transpose(x.rot);
    let a = et * (i.a * x.rot);
    let b = et * (i.b * x.rot);
    let c = et * (i.c * x.rot);
    if (all(x.pos == vec3<f32>(0.0))) {
        return ArtInertia(a, b, c);
    }
    let rx = skew(x.pos);
    let brx = b * rx;
    let rxc = rx * c;
    return ArtInertia(a - brx - transpose(brx) - rxc * rx, b + rxc, c);
}

// Rotation by theta about the unit axis a (Rodrigues).
fn axis_angle(a: vec3<f32>, theta: f32) -> mat3x3<f32> {
    let k = skew(a);
    let id = mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    return id + k * sin(theta) + (k * k) * (1.0 - cos(theta));
}

// Rotation matrix of the quaternion (w, x, y, z), normalized first.
fn quat_matrix(qr: vec4<f32>) -> mat3x3<f32> {
    let q = qr / length(qr);
    let w = q.x; let x = q.y; let y = q.z; let z = q.w;
    return mat3x3<f32>(
        vec3<f32>(1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)),
        vec3<f32>(2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x)),
        vec3<f32>(2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)));
}

// Hamilton product (w, x, y, z) layout.
fn quat_mul(a: vec4<f32>, b: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(
        a.x * b.x - a.y * b.y - a.z * b.z - a.w * b.w,
        a.x * b.y + a.y * b.x + a.z * b.w - a.w * b.z,
        a.x * b.z - a.y * b.w + a.z * b.x + a.w * b.y,
        a.x * b.w + a.y * b.z - a.z * b.y + a.w * b.x);
}
