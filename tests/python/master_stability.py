"""Linear stability analysis of the master's two-mass test system (orchestrator/master/tests/master_coupling.rs):
spectral radius of the macro-step map, both bodies integrated exactly (matrix exponential), Jacobi exchange.
Two models of the force output at a communication point:
  notes: F(t_n) = k_c(x2(t_n) - x1(t_n)) + d_c(...)  -- the force sees the partner's displacement at the
         communication point (the usual textbook exchange; docs/master.md compares both)
  fmi:   F(t_n) computed by the FMU at the end of its step from the input it was given over that step
         (held: x1(t_{n-1}); linear: its extrapolation) -- what an FMI 2.0 CS FMU can do (no get after set)
usage: master_stability.py ZETA [ZETA ...]   prints RAILRIG_JSON {"notes": {"hold": [...], "linear": [...]}, "fmi": {...}}
"""
import json
import numpy as np, scipy.linalg as sl, sys
kc=1e4; m=1.0; kg=0.01*kc; dg=2*0.05*np.sqrt(kg*m); wc=np.sqrt(2*kc)
def limit(zeta, variant, linear):
    dc=2*zeta*np.sqrt(kc*0.5)
    def rho(hw):
        h=hw/wc
        # body ODE: z=(x,v), z' = A z + B (f0 + f1 tau); exact via augmented expm
        def stepmat(k, c):
            A=np.array([[0,1],[-k/m,-c/m]]); B=np.array([[0],[1/m]])
            M=np.zeros((4,4)); M[:2,:2]=A; M[:2,2:3]=B; M[2,3]=1.0
            E=sl.expm(M*h); return E[:2,:2], E[:2,2], E[:2,3]   # z1 = Phi z0 + G0 f0 + G1 f1
        P1,G01,G11=stepmat(kg,dg); P2,G02,G12=stepmat(kc+kg,dc+dg)
        # state: x1 v1 x2 v2, and previous published (x1p v1p Fp) and, variant B, the input x1/v1 the coupler held
        # build linear map numerically by columns
        n=4+3+2
        T=np.zeros((n,n))
        for j in range(n):
            s=np.zeros(n); s[j]=1
            x1,v1,x2,v2,px1,pv1,pF,hx1,hv1=s
            # published at t_n: x1,v1 (states), F (coupler output computed w/ its held inputs hx1,hv1 at end)
            if variant=='A': F=kc*(x2-x1)+dc*(v2-v1)
            else: F=kc*(x2-hx1)+dc*(v2-hv1)
            if linear:
                dF=(F-pF)/h; dx1=(x1-px1)/h; dv1=(v1-pv1)/h
            else: dF=dx1=dv1=0
            z1=P1@[x1,v1]+G01*F+G11*dF
            f0=kc*x1+dc*v1; f1=kc*dx1+dc*dv1
            z2=P2@[x2,v2]+G02*f0+G12*f1
            nhx1=x1+dx1*h; nhv1=v1+dv1*h
            T[:,j]=[z1[0],z1[1],z2[0],z2[1],x1,v1,F,nhx1,nhv1]
        return max(abs(np.linalg.eigvals(T)))
    lo,hi=1e-3,4.0
    # scan then bisect
    hs=np.geomspace(lo,hi,400); st=[rho(x)<=1+1e-12 for x in hs]
    i=next((k for k in range(len(hs)) if not st[k]),None)
    if i is None: return float('inf')
    a,b=hs[i-1],hs[i]
    for _ in range(40):
        c=np.sqrt(a*b)
        if rho(c)<=1+1e-12: a=c
        else: b=c
    return a
zetas = [float(z) for z in sys.argv[1:]]
out = {name: {"hold": [limit(z, v, False) for z in zetas], "linear": [limit(z, v, True) for z in zetas]} for name, v in (("notes", "A"), ("fmi", "B"))}
print("RAILRIG_JSON " + json.dumps(out), flush=True)
