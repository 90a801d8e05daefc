// Enable Continue on the memorise step only after the study's minimum viewing time.

const button = document.querySelector("[data-countdown]");
const text = document.querySelector("[data-countdown-text]");
if (button) {
  const seconds = Number(button.dataset.minSeconds || 0);
  const started = performance.now();
  const tick = () => {
    const left = Math.ceil(seconds - (performance.now() - started) / 1000);
    if (left <= 0) {
      button.disabled = false;
      text.textContent = "";
      return;
    }
    button.disabled = true;
    text.textContent = `Continue is available in ${left} s.`;
    window.setTimeout(tick, 250);
  };
  tick();
}
