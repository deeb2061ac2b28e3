ptf ~
{
 "name": "recharge mound, K from a PEST++ template",
 "description": "A strip aquifer 0.5 m wide on an impermeable floor, recharged from above and draining through seepage faces on both open sides: the water table builds a mound whose height at the centre the Dupuit-Forchheimer solution gives as L sqrt(W/K) (L the half-width, W the recharge rate, K the conductivity).",
 "domain": {
  "min": [
   0.0,
   0.0
  ],
  "max": [
   0.5,
   0.25
  ]
 },
 "gravity": [
  0.0,
  -9.81
 ],
 "fluids": {
  "fresh": {
   "density": 1000.0,
   "viscosity": 0.001
  },
  "salt": {
   "density": 1025.0,
   "viscosity": 0.00105
  }
 },
 "media": [
  {
   "name": "sand",
   "polygon": [
    [
     0.0,
     0.0
    ],
    [
     0.5,
     0.0
    ],
    [
     0.5,
     0.25
    ],
    [
     0.0,
     0.25
    ]
   ],
   "porosity": 0.39,
   "conductivity_m_s": ~k                   ~
  }
 ],
 "water": [
  {
   "box": {
    "min": [
     0.0,
     0.0
    ],
    "max": [
     0.5,
     0.25
    ]
   },
   "fill_level_m": 0.05
  }
 ],
 "walls": {
  "left": "open",
  "right": "open",
  "bottom": "no_slip",
  "top": "open"
 },
 "inflows": [
  {
   "name": "recharge",
   "segment": [
    [
     0.0,
     0.2
    ],
    [
     0.5,
     0.2
    ]
   ],
   "thickness_m": 0.025,
   "velocity_m_s": [
    0.0,
    -0.001
   ],
   "salinity": 0.0,
   "pressure": {
    "fixed": {
     "pa": 0.0
    }
   }
  }
 ],
 "numerics": {
  "dx_m": 0.004,
  "dt": {
   "adaptive": {
    "porous": 1.0
   }
  },
  "pressure_sweeps": 5,
  "drag": "semi_implicit",
  "free_surface": "threshold_free"
 },
 "run": {
  "end_time_s": 200.0,
  "output_every_s": 50.0
 },
 "diagnostics": [
  {
   "kind": "water_table",
   "x_m": 0.25
  },
  {
   "kind": "head",
   "point": [
    0.25,
    0.01
   ]
  },
  {
   "kind": "water_table",
   "x_m": 0.125
  }
 ],
 "outputs": {
  "vtk": false,
  "png": false,
  "checkpoint": false
 }
}
