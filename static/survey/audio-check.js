// Play the sound check's spoken word when the participant asks for it.

const box = document.querySelector("[data-audio]");
const button = box.querySelector("[data-play-word]");
const audio = new Audio(box.dataset.audio);
button.addEventListener("click", () => {
  audio.currentTime = 0;
  audio.play();
});
