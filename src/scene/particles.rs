//! The particle arrays.

/// Particle arrays (structure of arrays). Velocity is the Darcy velocity.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub p: Vec<f64>,
    /// Relative salinity C in [0, 1].
    pub c: Vec<f64>,
    pub rho: Vec<f64>,
    pub m: Vec<f64>,
    /// Fluid volume Vp = m / rho (m^2 in 2D).
    pub vp: Vec<f64>,
    /// Fluid volume the particle was made with (sinks reduce vp and restore it).
    pub vp0: Vec<f64>,
    /// Volume exchanged with a sea boundary since the particle entered its band (m^2;
    /// positive out of the aquifer): which particle leaves or has a neighbour inserted.
    pub sea_acc: Vec<f64>,
    pub eps: Vec<f64>,
    pub inv_kappa: Vec<f64>,
    pub h: Vec<f64>,
    pub kind: Vec<u32>,
    /// Index of the inflow zone of an inflow particle (0 for fluid).
    pub zone: Vec<u32>,
    /// A stable identity, for following particles across the sort.
    pub id: Vec<u32>,
}

impl Particles {
    /// Sets particle i's porosity, drag and h from the medium at its position.
    pub fn take_medium(&mut self, i: usize, materials: &crate::material::MaterialMap) {
        let loc = materials.at([self.x[i], self.y[i]]);
        self.eps[i] = loc.eps;
        self.inv_kappa[i] = loc.inv_kappa;
        self.h[i] = materials.h(loc.eps);
    }

    /// Gives particle i the density rho, its volume kept (the mass follows).
    pub fn set_density_keep_volume(&mut self, i: usize, rho: f64) {
        self.m[i] *= rho / self.rho[i];
        self.rho[i] = rho;
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The f64 arrays, named.
    pub fn f64_arrays(&self) -> [(&'static str, &Vec<f64>); 14] {
        [
            ("x", &self.x),
            ("y", &self.y),
            ("ux", &self.ux),
            ("uy", &self.uy),
            ("p", &self.p),
            ("c", &self.c),
            ("rho", &self.rho),
            ("m", &self.m),
            ("vp", &self.vp),
            ("vp0", &self.vp0),
            ("sea_acc", &self.sea_acc),
            ("eps", &self.eps),
            ("inv_kappa", &self.inv_kappa),
            ("h", &self.h),
        ]
    }

    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        x: f64,
        y: f64,
        u: [f64; 2],
        p: f64,
        c: f64,
        rho: f64,
        vp: f64,
        kind: u32,
        zone: u32,
        id: u32,
    ) {
        self.x.push(x);
        self.y.push(y);
        self.ux.push(u[0]);
        self.uy.push(u[1]);
        self.p.push(p);
        self.c.push(c);
        self.rho.push(rho);
        self.m.push(rho * vp);
        self.vp.push(vp);
        self.vp0.push(vp);
        self.sea_acc.push(0.0);
        self.eps.push(1.0);
        self.inv_kappa.push(0.0);
        self.h.push(0.0);
        self.kind.push(kind);
        self.zone.push(zone);
        self.id.push(id);
    }

    /// Reorders every array by `order` (new index k takes old index order[k]).
    pub fn permute(&mut self, order: &[u32]) {
        fn g<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let n: Vec<T> = order.iter().map(|&i| v[i as usize]).collect();
            *v = n;
        }
        g(&mut self.x, order);
        g(&mut self.y, order);
        g(&mut self.ux, order);
        g(&mut self.uy, order);
        g(&mut self.p, order);
        g(&mut self.c, order);
        g(&mut self.rho, order);
        g(&mut self.m, order);
        g(&mut self.vp, order);
        g(&mut self.vp0, order);
        g(&mut self.sea_acc, order);
        g(&mut self.eps, order);
        g(&mut self.inv_kappa, order);
        g(&mut self.h, order);
        g(&mut self.kind, order);
        g(&mut self.zone, order);
        g(&mut self.id, order);
    }
}
