//! The passes' WGSL programs, each declared once as a [`Shader`]: its prelude, its file in
//! `src/shaders/` and the defines that select its variant. A pass builds its modules from its
//! `SHADERS`, and the naga validation test ([`super::all_shaders`]) validates the same list.

/// WGSL shared by all passes after the shadow map (frame uniform, visibility, phase, jitter).
pub const COMMON_WGSL: &str = include_str!("../shaders/common.wgsl");

/// WGSL of how a ray is integrated and marched (`ray_plan.wgsl`), part of the prelude.
pub const RAY_PLAN_WGSL: &str = include_str!("../shaders/ray_plan.wgsl");

/// The airlight functions (`airlight.wgsl`, Sun et al. 2005's F table); whoever includes them
/// declares `f_table` (hybrid's and analytic's scattering).
pub const AIRLIGHT_WGSL: &str = include_str!("../shaders/airlight.wgsl");

/// The object slot's uniform (`object.wgsl`), declared once for every pass that draws objects.
pub const OBJECT_WGSL: &str = include_str!("../shaders/object.wgsl");

/// The prelude of the passes after the shadow map.
pub const PRELUDE: &[&str] = &[COMMON_WGSL, RAY_PLAN_WGSL];

/// The prelude of the passes after the shadow map that draw objects.
pub const OBJECT_PRELUDE: &[&str] = &[COMMON_WGSL, RAY_PLAN_WGSL, OBJECT_WGSL];

/// One WGSL program: `prelude` (each piece as is), then the variant of `wgsl` that `defines`
/// select (see [`shader_variant`]).
#[derive(Clone, Copy, Debug)]
pub struct Shader {
    /// Label of its module.
    pub label: &'static str,
    /// WGSL prepended as is, in order.
    pub prelude: &'static [&'static str],
    /// The program's own WGSL, with `#ifdef` blocks.
    pub wgsl: &'static str,
    /// The defines that select its variant.
    pub defines: &'static [&'static str],
}

impl Shader {
    /// The full source.
    pub fn source(&self) -> String {
        let mut out: String = self.prelude.iter().map(|p| format!("{p}\n")).collect();
        out.push_str(&shader_variant(self.wgsl, self.defines));
        out
    }

    /// Its shader module.
    pub fn module(&self, device: &wgpu::Device) -> wgpu::ShaderModule {
        device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(self.label),
            source: wgpu::ShaderSource::Wgsl(self.source().into()),
        })
    }
}

/// Selects a variant of `source`: lines between `#ifdef NAME` (`#ifndef NAME`) and its
/// `#else`/`#endif` are kept when `NAME` is (is not) in `defines`, the `#else` part otherwise;
/// blocks nest.
pub fn shader_variant(source: &str, defines: &[&str]) -> String {
    let mut out = String::with_capacity(source.len());
    // Per open block: (this block's condition, whether the enclosing text is kept).
    let mut stack: Vec<(bool, bool)> = Vec::new();
    let mut keep = true;
    for line in source.lines() {
        let t = line.trim();
        let condition = match (t.strip_prefix("#ifdef "), t.strip_prefix("#ifndef ")) {
            (Some(name), _) => Some(defines.contains(&name.trim())),
            (_, Some(name)) => Some(!defines.contains(&name.trim())),
            _ => None,
        };
        if let Some(on) = condition {
            stack.push((on, keep));
            keep = keep && on;
        } else if t == "#else" {
            if let Some(&(on, outer)) = stack.last() {
                keep = outer && !on;
            }
        } else if t == "#endif" {
            if let Some((_, outer)) = stack.pop() {
                keep = outer;
            }
        } else if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn variants_keep_the_right_branch() {
        let src = "a\n#ifdef X\nb\n#else\nc\n#endif\nd\n";
        assert_eq!(super::shader_variant(src, &["X"]), "a\nb\nd\n");
        assert_eq!(super::shader_variant(src, &[]), "a\nc\nd\n");
        let nested = "#ifdef A\na\n#ifdef B\nb\n#else\nc\n#endif\n#else\nd\n#endif\n";
        assert_eq!(super::shader_variant(nested, &["A", "B"]), "a\nb\n");
        assert_eq!(super::shader_variant(nested, &["A"]), "a\nc\n");
        assert_eq!(super::shader_variant(nested, &["B"]), "d\n");
    }
}
