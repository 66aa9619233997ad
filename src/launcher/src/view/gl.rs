//! The legacy GL 1.x functions the viewer draws with, looked up by name through the
//! window system's GetProcAddress (glXGetProcAddress of the system libGL): with the shim
//! preloaded, that hands back the shim's own functions, so the shim sees every call.

use std::ffi::{c_void, CStr};

macro_rules! gl_functions {
    ($($field:ident = $name:literal : fn($($a:ty),*) $(-> $r:ty)?;)*) => {
        /// The GL functions, each checked present at load.
        pub struct Gl {
            $(pub $field: unsafe extern "C" fn($($a),*) $(-> $r)?,)*
        }
        impl Gl {
            /// Looks every function up; refuses a GL without one of them.
            pub fn load(mut get: impl FnMut(&CStr) -> *const c_void) -> Result<Gl, String> {
                Ok(Gl {
                    $($field: {
                        let p = get($name);
                        if p.is_null() {
                            return Err(format!("the GL has no {}", $name.to_string_lossy()));
                        }
                        // SAFETY: GetProcAddress returned the function of this name, whose C
                        // signature is the one written here (the GL 1.x specification).
                        unsafe { std::mem::transmute::<*const c_void, unsafe extern "C" fn($($a),*) $(-> $r)?>(p) }
                    },)*
                })
            }
        }
    };
}

gl_functions! {
    viewport = c"glViewport": fn(i32, i32, i32, i32);
    clear_color = c"glClearColor": fn(f32, f32, f32, f32);
    clear = c"glClear": fn(u32);
    enable = c"glEnable": fn(u32);
    matrix_mode = c"glMatrixMode": fn(u32);
    load_identity = c"glLoadIdentity": fn();
    frustum = c"glFrustum": fn(f64, f64, f64, f64, f64, f64);
    translatef = c"glTranslatef": fn(f32, f32, f32);
    rotatef = c"glRotatef": fn(f32, f32, f32, f32);
    lightfv = c"glLightfv": fn(u32, u32, *const f32);
    light_modelfv = c"glLightModelfv": fn(u32, *const f32);
    materialfv = c"glMaterialfv": fn(u32, u32, *const f32);
    materialf = c"glMaterialf": fn(u32, u32, f32);
    shade_model = c"glShadeModel": fn(u32);
    gen_lists = c"glGenLists": fn(i32) -> u32;
    new_list = c"glNewList": fn(u32, u32);
    end_list = c"glEndList": fn();
    call_list = c"glCallList": fn(u32);
    begin = c"glBegin": fn(u32);
    end = c"glEnd": fn();
    normal3fv = c"glNormal3fv": fn(*const f32);
    vertex3fv = c"glVertex3fv": fn(*const f32);
    get_error = c"glGetError": fn() -> u32;
    disable = c"glDisable": fn(u32);
    ortho = c"glOrtho": fn(f64, f64, f64, f64, f64, f64);
    color3f = c"glColor3f": fn(f32, f32, f32);
    raster_pos2i = c"glRasterPos2i": fn(i32, i32);
    list_base = c"glListBase": fn(u32);
    call_lists = c"glCallLists": fn(i32, u32, *const std::ffi::c_void);
    push_attrib = c"glPushAttrib": fn(u32);
    pop_attrib = c"glPopAttrib": fn();
    bitmap = c"glBitmap": fn(i32, i32, f32, f32, f32, f32, *const u8);
}
