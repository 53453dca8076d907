//! The window: winit events in, a software frame out through softbuffer.

use std::collections::HashSet;
use std::num::NonZeroU32;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use sightline::glam::DVec3;
use sightline::render::overlay::{draw_text, shade_rect};
use sightline::render::{Camera, FrameStats, Framebuffer, Method, RenderOptions, Renderer, Scene};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, DeviceId, ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{CursorGrabMode, Window, WindowId};

pub struct Config {
    pub scene: Scene,
    pub camera: Camera,
    pub options: RenderOptions,
    pub title: String,
    pub size: (usize, usize),
    pub frames: Option<u64>,
    pub screenshot: Option<PathBuf>,
    pub fps_cap: f64,
}

struct Gfx {
    window: Rc<Window>,
    surface: softbuffer::Surface<Rc<Window>, Rc<Window>>,
}

struct App {
    cfg: Config,
    gfx: Option<Gfx>,
    renderer: Renderer,
    fb: Framebuffer,
    keys: HashSet<KeyCode>,
    captured: bool,
    last: Instant,
    next_frame: Instant,
    frame_interval: Duration,
    frames: u64,
    fps: f64,
    last_stats: FrameStats,
    screenshots: u32,
    error: Option<anyhow::Error>,
}

/// Open the window and run until it closes (or `--frames` is reached).
pub fn run(cfg: Config) -> Result<()> {
    let event_loop = EventLoop::new().map_err(|e| anyhow!("cannot start the window system: {e}"))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        fb: Framebuffer::new(cfg.size.0, cfg.size.1),
        cfg,
        gfx: None,
        renderer: Renderer::new(),
        keys: HashSet::new(),
        captured: false,
        last: Instant::now(),
        next_frame: Instant::now(),
        frame_interval: Duration::from_secs_f64(1.0 / 120.0),
        frames: 0,
        fps: 0.0,
        last_stats: FrameStats::default(),
        screenshots: 0,
        error: None,
    };
    event_loop.run_app(&mut app).map_err(|e| anyhow!("window system error: {e}"))?;
    match app.error.take() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn capture_mouse(&mut self, on: bool) {
        let Some(gfx) = &self.gfx else { return };
        if on {
            let ok = gfx
                .window
                .set_cursor_grab(CursorGrabMode::Locked)
                .or_else(|_| gfx.window.set_cursor_grab(CursorGrabMode::Confined))
                .is_ok();
            gfx.window.set_cursor_visible(!ok);
            self.captured = ok;
        } else {
            let _ = gfx.window.set_cursor_grab(CursorGrabMode::None);
            gfx.window.set_cursor_visible(true);
            self.captured = false;
        }
    }

    /// Free flight: WASD along the view, Space/C up and down, Shift runs, arrows turn.
    fn update_camera(&mut self, dt: f64) {
        let k = |c| self.keys.contains(&c);
        let speed = if k(KeyCode::ShiftLeft) || k(KeyCode::ShiftRight) { 640.0 } else { 320.0 };
        let cam = &mut self.cfg.camera;
        let turn = 120.0 * dt;
        if k(KeyCode::ArrowLeft) {
            cam.yaw += turn;
        }
        if k(KeyCode::ArrowRight) {
            cam.yaw -= turn;
        }
        if k(KeyCode::PageUp) {
            cam.pitch = (cam.pitch + turn).min(89.0);
        }
        if k(KeyCode::PageDown) {
            cam.pitch = (cam.pitch - turn).max(-89.0);
        }
        let fwd = cam.forward();
        let right = cam.right();
        let mut mv = DVec3::ZERO;
        if k(KeyCode::KeyW) || k(KeyCode::ArrowUp) {
            mv += fwd;
        }
        if k(KeyCode::KeyS) || k(KeyCode::ArrowDown) {
            mv -= fwd;
        }
        if k(KeyCode::KeyD) {
            mv += right;
        }
        if k(KeyCode::KeyA) {
            mv -= right;
        }
        if k(KeyCode::Space) {
            mv += DVec3::Z;
        }
        if k(KeyCode::KeyC) || k(KeyCode::ControlLeft) {
            mv -= DVec3::Z;
        }
        if let Some(d) = mv.try_normalize() {
            cam.position += d * speed * dt;
        }
    }

    fn draw_hud(&mut self) {
        let s = &self.last_stats;
        let p = self.cfg.camera.position;
        let text = format!(
            "{:>4.0} fps {:>5.2} ms | {} | leaf {} | faces {} | {:.0} {:.0} {:.0}",
            self.fps, s.time_ms, s.method, s.camera_leaf, s.faces_drawn, p.x, p.y, p.z
        );
        let w = sightline::render::overlay::text_width(&text, 1) + 8;
        shade_rect(&mut self.fb, 0, 0, w, 14);
        draw_text(&mut self.fb, 4, 3, 1, 0x00FF_FFFF, &text);
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f64().min(0.1);
        self.last = now;
        if dt > 0.0 {
            self.fps = if self.fps == 0.0 { 1.0 / dt } else { self.fps * 0.95 + 0.05 / dt };
        }
        self.update_camera(dt);
        let Some(gfx) = &mut self.gfx else { return Ok(()) };
        let size = gfx.window.inner_size();
        let (w, h) = (size.width.max(1) as usize, size.height.max(1) as usize);
        if (w, h) != (self.fb.width, self.fb.height) {
            self.fb.resize(w, h);
        }
        gfx.surface
            .resize(
                NonZeroU32::new(w as u32).unwrap_or(NonZeroU32::MIN),
                NonZeroU32::new(h as u32).unwrap_or(NonZeroU32::MIN),
            )
            .map_err(|e| anyhow!("cannot size the window surface: {e}"))?;
        self.last_stats = self.renderer.render(&self.cfg.scene, &self.cfg.camera, &self.cfg.options, &mut self.fb);
        self.draw_hud();
        let gfx = self.gfx.as_mut().expect("checked above");
        let mut buffer = gfx.surface.buffer_mut().map_err(|e| anyhow!("cannot get the window buffer: {e}"))?;
        buffer.copy_from_slice(&self.fb.color);
        buffer.present().map_err(|e| anyhow!("cannot present the frame: {e}"))?;
        self.frames += 1;
        if self.cfg.frames.is_some_and(|n| self.frames >= n) {
            if let Some(path) = self.cfg.screenshot.clone() {
                self.fb.save_png(&path).with_context(|| format!("saving the screenshot {}", path.display()))?;
            }
            event_loop.exit();
        }
        Ok(())
    }

    fn screenshot(&mut self) -> Result<()> {
        self.screenshots += 1;
        let path = PathBuf::from(format!("walk-{:03}.png", self.screenshots));
        self.fb.save_png(&path).with_context(|| format!("saving {}", path.display()))?;
        eprintln!("walk: saved {}", path.display());
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        let attrs = Window::default_attributes()
            .with_title(self.cfg.title.clone())
            .with_inner_size(PhysicalSize::new(self.cfg.size.0 as u32, self.cfg.size.1 as u32));
        let window = match event_loop.create_window(attrs) {
            Ok(w) => Rc::new(w),
            Err(e) => return self.fail(event_loop, anyhow!("cannot create a window: {e}")),
        };
        let surface =
            softbuffer::Context::new(window.clone()).and_then(|ctx| softbuffer::Surface::new(&ctx, window.clone()));
        let surface = match surface {
            Ok(s) => s,
            Err(e) => return self.fail(event_loop, anyhow!("cannot create a drawing surface for the window: {e}")),
        };
        let hz = window.current_monitor().and_then(|m| m.refresh_rate_millihertz()).map(|m| f64::from(m) / 1000.0);
        let cap = if self.cfg.fps_cap > 0.0 { self.cfg.fps_cap } else { hz.filter(|&h| h >= 30.0).unwrap_or(120.0) };
        self.frame_interval = Duration::from_secs_f64(1.0 / cap);
        self.gfx = Some(Gfx { window, surface });
        self.capture_mouse(true);
        self.last = Instant::now();
        self.next_frame = Instant::now();
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Focused(false) => {
                self.capture_mouse(false);
                self.keys.clear();
            }
            WindowEvent::MouseInput { state: ElementState::Pressed, button: MouseButton::Left, .. } => {
                if !self.captured {
                    self.capture_mouse(true);
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else { return };
                if event.state == ElementState::Pressed {
                    self.keys.insert(code);
                    match code {
                        KeyCode::Escape => event_loop.exit(),
                        KeyCode::Digit1 => self.cfg.options.method = Method::ZBuffer,
                        KeyCode::Digit2 => self.cfg.options.method = Method::FrontToBack,
                        KeyCode::Digit3 => self.cfg.options.method = Method::Raycast,
                        KeyCode::F12 if !event.repeat => {
                            if let Err(e) = self.screenshot() {
                                eprintln!("walk: {e:#}");
                            }
                        }
                        _ => {}
                    }
                } else {
                    self.keys.remove(&code);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn device_event(&mut self, _event_loop: &ActiveEventLoop, _id: DeviceId, event: DeviceEvent) {
        if let DeviceEvent::MouseMotion { delta } = event {
            if self.captured {
                let cam = &mut self.cfg.camera;
                cam.yaw -= delta.0 * 0.15;
                cam.pitch = (cam.pitch - delta.1 * 0.15).clamp(-89.0, 89.0);
            }
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(gfx) = &self.gfx else { return };
        let now = Instant::now();
        if now >= self.next_frame {
            self.next_frame = (self.next_frame + self.frame_interval).max(now);
            gfx.window.request_redraw();
        }
        event_loop.set_control_flow(ControlFlow::WaitUntil(self.next_frame));
    }
}
