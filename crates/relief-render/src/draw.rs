//! The draw: pipelines built and cached per feature set and target format, each object's
//! uniforms and bind group, and the scene pass recorded into a command encoder.

use glam::Mat4;

use crate::gpu::Renderer;
use crate::material::AlphaMode;
use crate::mesh::{Vertex, VertexExtra};
use crate::pipeline::{Pass, PipelineKey};
use crate::resources::{DEPTH_FORMAT, PROBE_FORMAT, PROBE_UNCOVERED, SLOT_SAMPLER_BINDING};
use crate::scene::{Light, Lights, Scene};
use crate::timing::Timestamps;
use crate::uniforms::{GpuLight, GpuSlot, Uniforms, edge_index};
use crate::upload::MaterialInner;
use crate::RenderError;

impl Renderer {
    pub(crate) fn pipeline(&self, key: PipelineKey, color_format: wgpu::TextureFormat) -> Result<wgpu::RenderPipeline, RenderError> {
        let format = if key.pass == Pass::Color { color_format } else { PROBE_FORMAT };
        let mut cache = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(p) = cache.get(&(key, format)) {
            return Ok(p.clone());
        }
        let constants = key.features.constants();
        // Blending in the colour pass only (the probes' uint targets cannot blend; they take the
        // nearest surface, as opaque ones): premultiplied alpha, the shader having multiplied the
        // colour by alpha; the target's alpha stays 1 over the opaque background.
        let blend = key.features.alpha_blend && key.pass == Pass::Color;
        let color_target = wgpu::ColorTargetState {
            format,
            blend: blend.then_some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
            write_mask: wgpu::ColorWrites::ALL,
        };
        let (entry, targets): (&str, Vec<Option<wgpu::ColorTargetState>>) = match key.pass {
            Pass::Color => (key.features.fragment_entry(), vec![Some(color_target)]),
            Pass::Probe => ("fs_probe", vec![Some(PROBE_FORMAT.into()), Some(PROBE_FORMAT.into())]),
            Pass::Frame => ("fs_frame", vec![Some(PROBE_FORMAT.into()), Some(PROBE_FORMAT.into())]),
        };
        let mut name = match key.pass {
            Pass::Color => key.features.name(),
            Pass::Probe => format!("{}+probe", key.features.name()),
            Pass::Frame => format!("{}+frame", key.features.name()),
        };
        for (on, tag) in [(key.extra_per_vertex, "+vertex-extras"), (key.double_sided, "+double-sided")] {
            if on {
                name.push_str(tag);
            }
        }
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2, 4 => Float32x2],
        };
        // Colours and second UVs: the mesh's own per vertex, or one default element per instance.
        let extra_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<VertexExtra>() as u64,
            step_mode: if key.extra_per_vertex { wgpu::VertexStepMode::Vertex } else { wgpu::VertexStepMode::Instance },
            attributes: &wgpu::vertex_attr_array![5 => Float32x4, 6 => Float32x2],
        };
        let opts = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
        let pipeline = self
            .scoped("pipeline creation", || {
                self.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(&name),
                    layout: Some(&self.res.pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &self.res.module,
                        entry_point: Some("vs_main"),
                        compilation_options: opts.clone(),
                        buffers: &[Some(vertex_layout), Some(extra_layout)],
                    },
                    primitive: wgpu::PrimitiveState {
                        cull_mode: if key.double_sided { None } else { Some(wgpu::Face::Back) },
                        ..Default::default()
                    },
                    depth_stencil: Some(wgpu::DepthStencilState {
                        format: DEPTH_FORMAT,
                        // A blended surface tests depth against the opaque ones but hides nothing.
                        depth_write_enabled: Some(!blend),
                        depth_compare: Some(wgpu::CompareFunction::Less),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &self.res.module,
                        entry_point: Some(entry),
                        compilation_options: opts.clone(),
                        targets: &targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            })
            .map_err(|e| match e {
                RenderError::Gpu { message, .. } => RenderError::Pipeline { variant: name.clone(), adapter: self.info.name.clone(), message },
                // A lost device stays a lost device, not a pipeline that failed to build.
                other => other,
            })?;
        cache.insert((key, format), pipeline.clone());
        Ok(pipeline)
    }

    fn uniforms(&self, scene: &Scene, transform: Mat4, m: &MaterialInner, width: u32, height: u32) -> Uniforms {
        let finite_or = |m: Mat4, d: Mat4| if m.is_finite() { m } else { d };
        let model = finite_or(transform, Mat4::IDENTITY);
        let normal_matrix = finite_or(model.inverse().transpose(), Mat4::IDENTITY);
        let handedness = if model.determinant() < 0.0 { -1.0 } else { 1.0 };
        let p = &m.params;
        let Lights { ambient, lights } = &scene.lights;
        let mut gl = [GpuLight { pos_dir: [0.0; 4], color: [0.0; 4] }; 8];
        let mut count = 0;
        for l in lights.iter().take(8) {
            let (pd, c) = match *l {
                Light::Directional { towards, color } => (towards.extend(0.0), color),
                Light::Point { position, color } => (position.extend(1.0), color),
            };
            if pd.is_finite() && c.is_finite() {
                gl[count] = GpuLight { pos_dir: pd.to_array(), color: c.extend(0.0).to_array() };
                count += 1;
            }
        }
        let amplitude = p.height.as_ref().map_or(0.0, relief_field::Surface::amplitude);
        let eye = if scene.camera.eye.is_finite() { scene.camera.eye } else { glam::Vec3::ZERO };
        let clean = |v: glam::Vec3| if v.is_finite() { v } else { glam::Vec3::ZERO };
        Uniforms {
            view_proj: finite_or(scene.camera.view_projection(width, height), Mat4::IDENTITY).to_cols_array(),
            model: model.to_cols_array(),
            normal_matrix: normal_matrix.to_cols_array(),
            camera_pos: eye.extend(1.0).to_array(),
            ambient: clean(*ambient).extend(0.0).to_array(),
            albedo: p.albedo.extend(p.opacity).to_array(),
            specular: p.specular.to_array(),
            shininess: p.shininess,
            amplitude,
            horizon_softness: p.horizon_softness,
            handedness,
            shadow_hardness: p.parallax.shadow_hardness,
            min_steps: p.parallax.min_steps,
            max_steps: p.parallax.max_steps,
            refine_steps: p.parallax.refine_steps,
            budget: p.parallax.budget,
            shadow_min_steps: p.parallax.shadow_min_steps,
            shadow_max_steps: p.parallax.shadow_max_steps,
            light_count: count as u32,
            edge: edge_index(p.effective_edge()),
            pyramid_levels: m.pyramid.as_ref().map_or(0, |p| p.1),
            horizon_directions: m.horizon.as_ref().map_or(0, |h| h.1),
            _pad: [0; 2],
            pyramid_rows: {
                let mut rows = [[0u32; 4]; 4];
                if let Some(pyr) = &p.min_max_pyramid {
                    let mut row = 0;
                    for (k, l) in pyr.levels().iter().enumerate().take(16) {
                        rows[k / 4][k % 4] = row;
                        row += l.height;
                    }
                }
                rows
            },
            lights: gl,
            fade: p.parallax.fade.map_or([0.0; 2], |f| [f.start, f.end]),
            mip_steps: u32::from(p.parallax.mip_steps),
            horizon_encoding: m.horizon.as_ref().map_or(0, |h| h.2),
            slots: p.slots.all().map(GpuSlot::of),
            normal_rotation: p.slots.normal.transform.normal_rotation().to_cols_array(),
            alpha_cutoff: match p.alpha_mode {
                AlphaMode::Mask { cutoff } => cutoff,
                _ => 0.0,
            },
            _pad_tail: [0.0; 3],
            emissive: p.emissive.to_array(),
            metallic: p.metallic,
            roughness: p.roughness,
            occlusion_strength: p.occlusion_strength,
            _pad_end: [0; 2],
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn encode_scene(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        pass_kind: Pass,
        color_format: wgpu::TextureFormat,
        color_views: &[&wgpu::TextureView],
        width: u32,
        height: u32,
        timestamps: Option<&Timestamps>,
    ) -> Result<(), RenderError> {
        use wgpu::util::DeviceExt;
        // Opaque and masked objects first, in the scene's order; then the blended ones, farthest
        // first (by their world-space bounds' centre), each over everything nearer the back.
        let eye = scene.camera.eye;
        let distance = |o: &crate::scene::Object| {
            let d = o.transform.transform_point3(o.mesh.centre).distance(eye);
            if d.is_finite() { d } else { f32::INFINITY }
        };
        let blended = |o: &crate::scene::Object| o.material.inner.params.alpha_mode == AlphaMode::Blend;
        let mut order: Vec<&crate::scene::Object> = scene.objects.iter().filter(|o| !blended(o)).collect();
        let mut back_to_front: Vec<(f32, &crate::scene::Object)> = scene.objects.iter().filter(|o| blended(o)).map(|o| (distance(o), o)).collect();
        back_to_front.sort_by(|a, b| b.0.total_cmp(&a.0));
        order.extend(back_to_front.into_iter().map(|(_, o)| o));
        let mut draws = Vec::new();
        for obj in order {
            let m = &obj.material.inner;
            let key = PipelineKey {
                features: m.features,
                pass: pass_kind,
                extra_per_vertex: obj.mesh.extra.is_some(),
                double_sided: m.params.double_sided,
            };
            let pipeline = self.pipeline(key, color_format)?;
            let u = self.uniforms(scene, obj.transform, m, width, height);
            let buffer = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("uniforms"),
                contents: bytemuck::bytes_of(&u),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let r = &self.res;
            let pick = |v: &Option<wgpu::TextureView>, d: &wgpu::TextureView| v.as_ref().unwrap_or(d).clone();
            let views = [
                pick(&m.albedo, &r.dummy_filterable),
                pick(&m.normal, &r.dummy_filterable),
                pick(&m.height, &r.dummy_float),
                pick(&m.cone, &r.dummy_float),
                m.pyramid.as_ref().map_or_else(|| r.dummy_float.clone(), |p| p.0.clone()),
                m.horizon.as_ref().map_or_else(|| r.dummy_array.clone(), |h| h.0.clone()),
            ];
            let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }];
            for (k, v) in views.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: k as u32 + 1, resource: wgpu::BindingResource::TextureView(v) });
            }
            entries.push(wgpu::BindGroupEntry { binding: 7, resource: wgpu::BindingResource::Sampler(&m.sampler) });
            for (k, s) in m.slot_samplers.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: SLOT_SAMPLER_BINDING + k as u32, resource: wgpu::BindingResource::Sampler(s) });
            }
            // glTF's metallic-roughness, occlusion and emissive maps (white 1x1s where absent).
            let gltf_views = [pick(&m.metallic_roughness, &r.dummy_filterable), pick(&m.occlusion, &r.dummy_filterable), pick(&m.emissive, &r.dummy_filterable)];
            for (k, v) in gltf_views.iter().enumerate() {
                entries.push(wgpu::BindGroupEntry { binding: k as u32 + 8, resource: wgpu::BindingResource::TextureView(v) });
            }
            let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("draw"), layout: &r.layout, entries: &entries });
            draws.push((pipeline, bind, obj.mesh.clone()));
        }
        let bg = scene.background;
        let clear = match pass_kind {
            Pass::Color => wgpu::Color { r: f64::from(bg.x), g: f64::from(bg.y), b: f64::from(bg.z), a: 1.0 },
            Pass::Probe | Pass::Frame => wgpu::Color { r: 0.0, g: 0.0, b: 0.0, a: PROBE_UNCOVERED },
        };
        let attachments: Vec<Option<wgpu::RenderPassColorAttachment<'_>>> = color_views
            .iter()
            .map(|v| {
                Some(wgpu::RenderPassColorAttachment {
                    view: v,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
                })
            })
            .collect();
        let depth = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("depth"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let depth_view = depth.create_view(&Default::default());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &attachments,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps.map(Timestamps::pass_writes),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        for (pipeline, bind, mesh) in &draws {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, mesh.extra.as_ref().unwrap_or(&self.res.default_extra).slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.count, 0, 0..1);
        }
        Ok(())
    }
}
