# Sampled: family obstacles, seed 3, params {'count': 10, 'radius': 0.2, 'spacing': 0.9, 'jitter': 0.05}
# (python -m pipeline.design.family)
name: sample-obstacles-3
copies: 64
boundary:
- 0.0
- 0.0
- 4.0
- 4.0
light:
- 2.0
- 3.5
start:
  x:
  - 0.4
  - 3.6
  y:
  - 0.3
  - 0.8
  yaw:
  - -3.14159
  - 3.14159
cylinders:
- centre:
  - 1.0891228190495663
  - 1.5016740182621364
  radius: 0.2
- centre:
  - 1.9930628020414178
  - 1.508679857143814
  radius: 0.2
- centre:
  - 2.923783778729216
  - 1.5456267254836098
  radius: 0.2
- centre:
  - 1.5284201163748794
  - 2.144854720707982
  radius: 0.2
- centre:
  - 2.4696215996670157
  - 2.1092720749012486
  radius: 0.2
- centre:
  - 3.3001490083508838
  - 2.177346027476641
  radius: 0.2
- centre:
  - 1.0798401223016876
  - 2.7413986002034334
  radius: 0.2
- centre:
  - 2.0391711070445155
  - 2.7685162939890904
  radius: 0.2
- centre:
  - 0.6471309665181832
  - 3.4173277009648815
  radius: 0.2
- centre:
  - 3.303034600766247
  - 3.410696509565562
  radius: 0.2
walls: []
