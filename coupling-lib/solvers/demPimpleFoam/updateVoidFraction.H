// erodem: the void fraction of the particles at the new time level. After
// ++runTime, so that alpha.oldTime() keeps the previous level for fvc::ddt(alpha).
engine.setVoidFraction(alpha);
alphaf = fvc::interpolate(alpha);
alphaPhi = alphaf*phi;
if (alphaPressure)
{
    alphaP = alpha;
}
