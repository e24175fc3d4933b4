a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]
j: &j [*i,*i,*i,*i,*i,*i,*i,*i,*i]
name: *j
iterations: 50
goal:
  position:
  - 40.0
  - 40.0
robots:
- name: leader
  role: leader
  start:
  - 0.0
  - 0.0
- name: follower
  role: follower
  follows: leader
  start:
  - 10.0
  - 0.0
  min_distance: 2.0
obstacles:
- position:
  - 20.0
  - 18.0
- position:
  - 30.0
  - 25.0
  radius: 1.0
