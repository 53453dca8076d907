//! The window: winit events in, a software frame out through softbuffer. Simulation runs in
//! fixed ticks of the game's tick rate; frames are paced to the display (or a cap) and show
//! the state between the last two ticks.

use std::num::NonZeroU32;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};
use sightline::render::{Framebuffer, Method};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, DeviceId, ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{CursorGrabMode, Window, WindowId};

use super::game::{Game, View};
use super::script::{self, WalkScript};

pub struct Config {
    pub game: Game,
    pub script: Option<WalkScript>,
    pub title: String,
    pub size: (usize, usize),
    pub frames: Option<u64>,
    pub screenshot: Option<PathBuf>,
    pub fps_cap: f64,
    /// How screenshots are written (`--force`, the input guard).
    pub policy: sightline::atomic::WritePolicy,
}

struct Gfx {
    window: Rc<Window>,
    surface: softbuffer::Surface<Rc<Window>, Rc<Window>>,
}

struct App {
    game: Game,
    script: Option<script::Player>,
    title: String,
    size: (usize, usize),
    max_frames: Option<u64>,
    screenshot: Option<PathBuf>,
    fps_cap: f64,
    policy: sightline::atomic::WritePolicy,
    gfx: Option<Gfx>,
    fb: Framebuffer,
    captured: bool,
    last: Instant,
    accumulator: f64,
    next_frame: Instant,
    frame_interval: Duration,
    frames: u64,
    screenshots: u32,
    error: Option<anyhow::Error>,
}

/// Open the window and run until it closes (or `--frames` / the script ends).
pub fn run(cfg: Config) -> Result<()> {
    let event_loop = EventLoop::new().map_err(|e| anyhow!("cannot start the window system: {e}"))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        fb: Framebuffer::new(cfg.size.0, cfg.size.1),
        game: cfg.game,
        script: cfg.script.map(script::Player::new),
        title: cfg.title,
        size: cfg.size,
        max_frames: cfg.frames,
        screenshot: cfg.screenshot,
        fps_cap: cfg.fps_cap,
        policy: cfg.policy,
        gfx: None,
        captured: false,
        last: Instant::now(),
        accumulator: 0.0,
        next_frame: Instant::now(),
        frame_interval: Duration::from_secs_f64(1.0 / 120.0),
        frames: 0,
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

    fn key(&mut self, code: KeyCode, down: bool, repeat: bool, event_loop: &ActiveEventLoop) {
        let h = &mut self.game.held;
        let slot = match code {
            KeyCode::KeyW | KeyCode::ArrowUp => Some(&mut h.forward),
            KeyCode::KeyS | KeyCode::ArrowDown => Some(&mut h.back),
            KeyCode::KeyA => Some(&mut h.left),
            KeyCode::KeyD => Some(&mut h.right),
            KeyCode::ArrowLeft => Some(&mut h.turn_left),
            KeyCode::ArrowRight => Some(&mut h.turn_right),
            KeyCode::PageUp => Some(&mut h.look_up),
            KeyCode::PageDown => Some(&mut h.look_down),
            KeyCode::Space => Some(&mut h.jump),
            KeyCode::KeyC | KeyCode::ControlLeft | KeyCode::ControlRight => Some(&mut h.crouch),
            KeyCode::ShiftLeft | KeyCode::ShiftRight => Some(&mut h.run),
            _ => None,
        };
        if let Some(s) = slot {
            *s = down;
            return;
        }
        if !down || repeat {
            return;
        }
        let g = &mut self.game;
        match code {
            KeyCode::Escape => {
                if g.paused {
                    event_loop.exit();
                } else {
                    g.paused = true;
                    g.held = Default::default();
                    self.capture_mouse(false);
                }
            }
            KeyCode::Enter if g.paused => {
                g.paused = false;
                self.capture_mouse(true);
            }
            KeyCode::Digit1 => g.set_method(Method::ZBuffer),
            KeyCode::Digit2 => g.set_method(Method::FrontToBack),
            KeyCode::Digit3 => g.set_method(Method::Raycast),
            KeyCode::Digit4 => g.set_method(Method::Painter),
            KeyCode::Digit5 => g.set_method(Method::BspPainter),
            KeyCode::KeyN => g.toggle_noclip(),
            KeyCode::F1 => g.show_help = !g.show_help,
            KeyCode::F2 => g.toggle("frustum culling", |o| &mut o.cull.frustum),
            KeyCode::F3 => g.toggle("back-face culling", |o| &mut o.cull.backface),
            KeyCode::F4 => g.view = if g.view == View::Overdraw { View::Normal } else { View::Overdraw },
            KeyCode::F5 => g.view = if g.view == View::Cells { View::Normal } else { View::Cells },
            KeyCode::F6 => g.toggle_pvs_view(),
            KeyCode::BracketLeft | KeyCode::BracketRight => {
                let up = matches!(code, KeyCode::BracketRight);
                let t = g.options.lod_tau;
                g.options.lod_tau = if up {
                    (t * 2.0).clamp(0.25, 64.0)
                } else if t <= 0.25 {
                    0.0
                } else {
                    t / 2.0
                };
                let t = g.options.lod_tau;
                g.say(format!("LOD tau {t} px{}", if t == 0.0 { " (full detail)" } else { "" }));
            }
            KeyCode::KeyL => g.toggle("LOD tint", |o| &mut o.lod_tint),
            KeyCode::KeyO => g.toggle("objects", |o| &mut o.objects),
            KeyCode::KeyT => g.toggle_shading(),
            KeyCode::KeyB => g.toggle("overbright", |o| &mut o.overbright),
            KeyCode::KeyG => g.cycle_prop_shading(),
            KeyCode::F11 => g.cycle_gamma(),
            KeyCode::F9 => g.toggle("portal culling", |o| &mut o.cull.portals),
            KeyCode::F8 => g.toggle("PVS culling", |o| &mut o.cull.pvs),
            KeyCode::F7 => g.toggle_pointfile(),
            KeyCode::F12 => {
                if let Err(e) = self.screenshot() {
                    eprintln!("walk: {e:#}");
                }
            }
            _ => {}
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f64().min(0.25);
        self.last = now;
        self.game.frame_done(now);
        // Fixed ticks for the time that passed (none while paused).
        let tick = 1.0 / self.game.tick_rate;
        if !self.game.paused {
            self.accumulator += dt;
            while self.accumulator >= tick {
                if let Some(s) = &mut self.script {
                    if s.done(&self.game) {
                        break;
                    }
                    s.apply(&mut self.game);
                }
                self.game.tick();
                self.accumulator -= tick;
            }
        }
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
        let alpha = if self.game.paused { 1.0 } else { self.accumulator / tick };
        self.game.render(&mut self.fb, alpha);
        let gfx = self.gfx.as_mut().ok_or_else(|| anyhow!("the window went away"))?;
        let mut buffer = gfx.surface.buffer_mut().map_err(|e| anyhow!("cannot get the window buffer: {e}"))?;
        buffer.copy_from_slice(&self.fb.color);
        buffer.present().map_err(|e| anyhow!("cannot present the frame: {e}"))?;
        self.frames += 1;
        let script_done = self.script.as_ref().is_some_and(|s| s.done(&self.game));
        if script_done || self.max_frames.is_some_and(|n| self.frames >= n) {
            if let Some(path) = self.screenshot.clone() {
                self.fb
                    .save_png(&path, self.policy)
                    .with_context(|| format!("saving the screenshot {}", path.display()))?;
            }
            if self.script.is_some() {
                println!("{}", self.game.summary(self.frames));
            }
            event_loop.exit();
        }
        Ok(())
    }

    fn screenshot(&mut self) -> Result<()> {
        loop {
            self.screenshots += 1;
            let path = PathBuf::from(format!("walk-{:03}.png", self.screenshots));
            if !path.exists() {
                self.fb.save_png(&path, self.policy).with_context(|| format!("saving {}", path.display()))?;
                eprintln!("walk: saved {}", path.display());
                self.game.say(format!("saved {}", path.display()));
                return Ok(());
            }
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        let attrs = Window::default_attributes()
            .with_title(self.title.clone())
            .with_inner_size(PhysicalSize::new(self.size.0 as u32, self.size.1 as u32));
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
        let cap = if self.fps_cap > 0.0 { self.fps_cap } else { hz.filter(|&h| h >= 30.0).unwrap_or(120.0) };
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
                self.game.held = Default::default();
            }
            // Focus coming back (or arriving: X sends focus out, then in, as the window maps)
            // captures the mouse again unless the game is paused.
            WindowEvent::Focused(true) if !self.game.paused && !self.captured => self.capture_mouse(true),
            WindowEvent::MouseInput { state: ElementState::Pressed, button: MouseButton::Left, .. } => {
                self.game.paused = false;
                if !self.captured {
                    self.capture_mouse(true);
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    self.key(code, event.state == ElementState::Pressed, event.repeat, event_loop);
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
            if self.captured && !self.game.paused {
                self.game.turn(-delta.0 * 0.15, -delta.1 * 0.15);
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
