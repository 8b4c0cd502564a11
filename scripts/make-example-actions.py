#!/usr/bin/env python3
# Regenerates examples/actions/*.json, the example actions `scripts/demo.sh` imports.
# Poses are written with 4-decimal positions and 6-decimal quaternions, as a person
# would edit them; the importer normalizes the quaternions (tolerance 1e-3).
# Relative poses for the marker example are computed here from absolute targets:
# T(theta_f) = T(phi_f)^-1 * T(theta_base), as at demonstration time.
import json, math, os, re
OUT=os.path.join(os.path.dirname(os.path.abspath(__file__)),"..","examples","actions")
def q_rpy(r,p,y):
    cr,sr=math.cos(r/2),math.sin(r/2); cp,sp=math.cos(p/2),math.sin(p/2); cy,sy=math.cos(y/2),math.sin(y/2)
    w=cr*cp*cy+sr*sp*sy; x=sr*cp*cy-cr*sp*sy; yv=cr*sp*cy+sr*cp*sy; z=cr*cp*sy-sr*sp*cy
    if w<0: w,x,yv,z=-w,-x,-yv,-z
    return [x,yv,z,w]
def qmul(a,b):
    ax,ay,az,aw=a; bx,by,bz,bw=b
    return [aw*bx+ax*bw+ay*bz-az*by, aw*by-ax*bz+ay*bw+az*bx, aw*bz+ax*by-ay*bx+az*bw, aw*bw-ax*bx-ay*by-az*bz]
def qconj(q): return [-q[0],-q[1],-q[2],q[3]]
def qrot(q,v):
    r=qmul(qmul(q,[v[0],v[1],v[2],0]),qconj(q)); return r[:3]
def rnd(v,n=4): return round(v,n)
def pose(p,q): return {"position":[rnd(c) for c in p],"orientation":{"x":rnd(q[0],6),"y":rnd(q[1],6),"z":rnd(q[2],6),"w":rnd(q[3],6)}}
def rel(p_abs,q_abs,p_f,q_f):
    d=[p_abs[i]-p_f[i] for i in range(3)]
    return qrot(qconj(q_f),d), qmul(qconj(q_f),q_abs)
def arm(frame,p,q,g,joints=None):
    d={"frame":frame,"pose":pose(p,q),"gripper":g}
    if joints is not None: d["joints"]=joints
    return d
def box_points(w,l,h,n=4):
    pts=[]
    for i in range(n+1):
        for j in range(n+1):
            pts.append([rnd(-w/2+w*i/n,4),rnd(-l/2+l*j/n,4),rnd(h/2,4)])
    for i in range(n+1):
        for k in range(1,3):
            z=rnd(h/2-h*k/2,4)
            pts.append([rnd(-w/2+w*i/n,4),rnd(-l/2,4),z]); pts.append([rnd(-w/2+w*i/n,4),rnd(l/2,4),z])
    return pts
down=q_rpy(0,math.pi/2,0)
ident=[0,0,0,1]
left_tuck=arm("base",[0.05,0.65,0.85],ident,"open")
# 1. pick and place a sponge
sp_p=[0.62,-0.18,0.76]; sp_q=q_rpy(0,0,0.35)
dn_yaw=q_rpy(0,1.4,0.35)  # tilted a little, turned like the bin
J=[-0.45,0.35,-1.2,-1.6,-2.9,-1.1,1.4]
steps=[]
for (fr,p,q,g,j) in [("sponge",[0,0,0.15],down,"open",J),("sponge",[0,0,0.03],down,"open",None),("sponge",[0,0,0.03],down,"closed",None),
                   ("sponge",[0,0,0.20],down,"closed",None),("base",[0.55,-0.48,0.95],dn_yaw,"closed",None),("base",[0.55,-0.48,0.95],dn_yaw,"open",None)]:
    steps.append({"right":arm(fr,p,q,g,j),"left":left_tuck})
a1={"name":"put the sponge in the bin","landmarks":[{"name":"sponge","type":"object","pose":pose(sp_p,sp_q),"dimensions":[0.09,0.14,0.045],"points":box_points(0.09,0.14,0.045)}],"steps":steps}
# 2. two-arm tray lift
tr_p=[0.7,0.0,0.74]; tr_q=ident
rq=q_rpy(0,0,math.pi/2); lq=q_rpy(0,0,-math.pi/2)
steps=[]
for (y_out,dz,g) in [(0.32,0.02,"open"),(0.24,0.0,"open"),(0.24,0.0,"closed"),(0.24,0.12,"closed"),(0.24,0.0,"closed"),(0.24,0.0,"open"),(0.32,0.02,"open")]:
    steps.append({"right":arm("tray",[0,-y_out,dz],rq,g),"left":arm("tray",[0,y_out,dz],lq,g)})
a2={"name":"lift the tray with both arms","landmarks":[{"name":"tray","type":"object","pose":pose(tr_p,tr_q),"dimensions":[0.30,0.45,0.04],"points":box_points(0.30,0.45,0.04,3)}],"steps":steps}
# 3. cup to a shelf marked by a fiducial
cup_p=[0.6,0.15,0.80]
tag_p=[0.85,-0.3,1.10]; tag_q=q_rpy(0,-math.pi/2,0)
place=[0.80,-0.30,1.02]; retreat=[0.68,-0.30,1.04]
steps=[]
for (fr,p,g) in [("cup",[-0.12,0,0.02],"open"),("cup",[-0.02,0,0.02],"open"),("cup",[-0.02,0,0.02],"closed"),("cup",[-0.02,0,0.15],"closed"),
                 ("shelf tag",place,"closed"),("shelf tag",place,"open"),("shelf tag",retreat,"open")]:
    if fr=="shelf tag":
        pr,qr=rel(p,ident,tag_p,tag_q); steps.append({"right":arm(fr,pr,qr,g),"left":left_tuck})
    else:
        steps.append({"right":arm(fr,p,ident,g),"left":left_tuck})
a3={"name":"put the cup on the tagged shelf","landmarks":[
  {"name":"cup","type":"object","pose":pose(cup_p,ident),"dimensions":[0.08,0.08,0.11],"points":box_points(0.08,0.08,0.11,2)},
  {"name":"shelf tag","type":"marker","pose":pose(tag_p,tag_q),"marker_id":12}],"steps":steps}
for fn,a in [("01_pick_place_sponge.json",a1),("02_two_arm_tray_lift.json",a2),("03_cup_to_tagged_shelf.json",a3)]:
    with open(os.path.join(OUT,fn),"w") as f:
        t=json.dumps({"format":"pbd-actions","version":1,"actions":[a]},indent=2)
        t=re.sub(r'\[\s+([-0-9.e,\s]+?)\s+\]', lambda m: '['+', '.join(x.strip() for x in m.group(1).split(','))+']', t)
        f.write(t+"\n")
